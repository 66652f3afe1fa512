"""pip install of the Python package diffeomap: setuptools drives the project's CMake build.

The documented, offline way (Debian packages only: python3-venv python3-setuptools python3-wheel
pybind11-dev python3-dev python3-numpy and the C++ build dependencies of ./run):

    /usr/bin/python3 -m venv --system-site-packages v && v/bin/pip install --no-build-isolation .

CMake configures the source tree into build/pip (DIFFEOMAP_CMAKE_BUILD_DIR to change it) with this
interpreter, builds the extensions (diffeomap._core, and diffeomap._compiler unless
DIFFEOMAP_PIP_COMPILER=0) and the package directory build/.../python/diffeomap/ is what gets
installed. DIFFEOMAP_PREBUILT=DIR packages an existing DIR/python/diffeomap without running CMake.
"""
import importlib.util
import os
import pathlib
import re
import shutil
import subprocess
import sys

# A python3 that is not Debian's (pyenv, conda) first on the PATH lacks the Debian packages the
# offline build uses; without `wheel`, pip's message ("invalid command 'bdist_wheel'") does not say
# so. One line that names the interpreter to use instead.
_MISSING = [m for m in ("setuptools", "wheel", "numpy") if importlib.util.find_spec(m) is None]
if _MISSING:
    sys.exit(f"diffeomap setup.py: {sys.executable} (Python {sys.version.split()[0]}) has no "
             f"{', '.join(_MISSING)}; the offline build needs Debian's /usr/bin/python3 with python3-setuptools "
             "python3-wheel python3-numpy: /usr/bin/python3 -m venv --system-site-packages v && "
             "v/bin/pip install --no-build-isolation .")

from setuptools import Extension, setup  # noqa: E402
from setuptools.command.build_ext import build_ext  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent
VERSION = re.search(r"project\(diffeomap VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text()).group(1)


class CMakeBuild(build_ext):
    """Builds the extensions with CMake and copies build/.../python/diffeomap into the wheel."""

    def run(self):
        prebuilt = os.environ.get("DIFFEOMAP_PREBUILT")
        if prebuilt:
            package = pathlib.Path(prebuilt).resolve() / "python" / "diffeomap"
        else:
            build = pathlib.Path(os.environ.get("DIFFEOMAP_CMAKE_BUILD_DIR", ROOT / "build" / "pip")).resolve()
            compiler = os.environ.get("DIFFEOMAP_PIP_COMPILER", "1") != "0"
            subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                            "-DDIFFEOMAP_PYTHON=ON", f"-DPython_EXECUTABLE={sys.executable}",
                            "-DDIFFEOMAP_BUILD_TESTS=OFF", "-DDIFFEOMAP_BUILD_BENCHMARKS=OFF",
                            "-DDIFFEOMAP_BUILD_SAMPLES=OFF", f"-DDIFFEOMAP_BUILD_COMPILER={'ON' if compiler else 'OFF'}"],
                           check=True)
            targets = ["diffeomap_python"] + (["diffeomap_python_compiler"] if compiler else [])
            jobs = os.environ.get("JOBS", str(os.cpu_count() or 1))
            subprocess.run(["cmake", "--build", str(build), "-j", jobs, "--target", *targets], check=True)
            package = build / "python" / "diffeomap"
        if not (package / "__init__.py").exists():
            raise RuntimeError(f"{package}: no built diffeomap package there")
        out = pathlib.Path(self.build_lib) / "diffeomap"
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(package, out, ignore=shutil.ignore_patterns("__pycache__"))


setup(
    name="diffeomap",
    version=VERSION,
    description="Diffeomap: compiled diffeomorphisms of polygon environments and a multi-UAV cooperative search",
    packages=[],  # the package comes whole from the CMake build (CMakeBuild)
    ext_modules=[Extension("diffeomap._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": str(ROOT / "build" / "pip" / "setuptools")}},
    python_requires=">=3.8",
    install_requires=["numpy"],
    zip_safe=False,
)
