"""Shared fixtures of the Python suite: paths from CTest's environment and a compiled scenario1."""
import os
import pathlib
import shutil
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("DIFFEOMAP_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SAMPLES = SOURCE / "samples"


def tool(name):
    """Path of a CLI built by CMake (DIFFEOMAP_MAPCOMPILER, DIFFEOMAP_SEARCHSIM) or on PATH."""
    path = os.environ.get("DIFFEOMAP_" + name.upper()) or shutil.which(name)
    if not path:
        pytest.skip(f"{name} is not built (DIFFEOMAP_{name.upper()} unset)")
    return path


@pytest.fixture(scope="session")
def scenario1_dmap(tmp_path_factory):
    """samples/scenario1.geojson compiled by the mapcompiler CLI at the default grid (≈ 1 s)."""
    out = tmp_path_factory.mktemp("maps") / "scenario1.dmap"
    subprocess.run([tool("mapcompiler"), "compile", str(SAMPLES / "scenario1.geojson"), "-o", str(out), "-q"],
                   check=True, capture_output=True)
    return out


@pytest.fixture(scope="session")
def scenario1_map(scenario1_dmap):
    import diffeomap
    return diffeomap.Map.load(str(scenario1_dmap))
