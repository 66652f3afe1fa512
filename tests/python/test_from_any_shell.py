"""The documented commands work whatever python3 comes first on the PATH (issue 32, item 3), and
diffeomap.bench finds the searchsim built beside the package (item 4)."""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from conftest import SOURCE


def foreign_python3(folder):
    """A `python3` first on the PATH that is not Debian's: it fails as a pyenv python3 without
    Debian's packages does, so a command that calls it shows."""
    shim = pathlib.Path(folder) / "bin" / "python3"
    shim.parent.mkdir(parents=True)
    shim.write_text("#!/bin/sh\necho \"foreign python3: error: invalid command 'bdist_wheel'\" >&2\nexit 1\n")
    shim.chmod(0o755)
    return shim.parent


def shell_block(markdown, heading):
    """The first ```sh block after `heading` in a Markdown file."""
    text = markdown.read_text()
    start = text.index(heading)
    return re.search(r"```sh\n(.*?)```", text[start:], re.S).group(1)


def test_readme_quick_start_with_a_foreign_python3_first_on_path(tmp_path):
    build = os.environ.get("DIFFEOMAP_BUILD_DIR")
    if not build or not (SOURCE / ".git").exists():
        pytest.skip("needs DIFFEOMAP_BUILD_DIR (CTest) and a git checkout to clone")
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", str(SOURCE), str(clone)], check=True)
    # the working tree's README, which the test is about (the clone has the committed files)
    shutil.copy(SOURCE / "README.md", clone / "README.md")
    script = shell_block(clone / "README.md", "## Python quick start")
    path = f"{foreign_python3(tmp_path / 'pyenv')}:{os.environ['PATH']}"
    assert shutil.which("python3", path=path) == str(tmp_path / "pyenv" / "bin" / "python3")
    # DIFFEOMAP_PREBUILT: setup.py packages this build instead of building the extensions again
    env = dict(os.environ, PATH=path, DIFFEOMAP_PREBUILT=build, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    env.pop("PYTHONPATH", None)
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=clone, env=env, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "foreign python3" not in done.stderr
    assert (clone / "s1.dmap").stat().st_size > 0
    assert "[[" in done.stdout  # the printed phi of two points and the positions


def test_setup_py_names_the_python_it_needs():
    # -S: an interpreter without Debian's site packages (no setuptools, wheel or numpy)
    done = subprocess.run([sys.executable, "-S", str(SOURCE / "setup.py"), "--version"], capture_output=True,
                          text=True, cwd=SOURCE)
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "has no setuptools, wheel, numpy" in lines[0] and "/usr/bin/python3 -m venv" in lines[0]


def test_bench_uses_the_searchsim_built_beside_the_package(monkeypatch):
    import diffeomap.bench
    built = os.environ.get("DIFFEOMAP_SEARCHSIM")
    if not built:
        pytest.skip("searchsim is not built")
    monkeypatch.delenv("DIFFEOMAP_SEARCHSIM")
    monkeypatch.setenv("PATH", "/usr/bin:/bin")  # no searchsim on it
    assert os.path.samefile(diffeomap.bench.searchsim_path(), built)
    assert diffeomap.bench.searchsim_path("/x/searchsim") == "/x/searchsim"  # an explicit one wins
