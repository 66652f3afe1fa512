"""The documented install: python3 -m venv --system-site-packages v && v/bin/pip install
--no-build-isolation . — here with DIFFEOMAP_PREBUILT (setup.py packages this build's
python/diffeomap instead of configuring CMake again, which CI already did); the package then
imports from the venv outside the source tree."""
import os
import subprocess
import sys

import pytest

from conftest import SOURCE


def test_pip_install_into_a_venv(tmp_path, scenario1_dmap):
    build = os.environ.get("DIFFEOMAP_BUILD_DIR")
    if not build:
        pytest.skip("DIFFEOMAP_BUILD_DIR unset (run through CTest)")
    venv = tmp_path / "v"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    env = dict(os.environ, DIFFEOMAP_PREBUILT=build, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    env.pop("PYTHONPATH", None)
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-build-isolation", str(SOURCE)],
                   check=True, env=env, cwd=tmp_path, capture_output=True)
    code = ("import diffeomap, sys; m = diffeomap.Map.load(sys.argv[1]); "
            "print(diffeomap.__file__); print(m.phi(m.box.mean(axis=0)).shape)")
    out = subprocess.run([str(venv / "bin" / "python"), "-c", code, str(scenario1_dmap)], check=True, env=env,
                         cwd=tmp_path, capture_output=True, text=True).stdout.splitlines()
    assert out[0].startswith(str(venv)) and out[1] == "(2,)"
