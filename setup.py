"""Builds the Python package edgegroups: python/edgegroups plus the extension module
_edgegroups, compiled by the project's CMake build (python/CMakeLists.txt).

    python3 -m venv --system-site-packages VENV && VENV/bin/pip install --no-build-isolation .

needs nothing beyond Debian's packages (tools/install_deps.sh): setuptools, wheel, cmake,
a C++17 compiler, pybind11-dev and the library's dependencies. The CMake build goes to
build-python/ (EDGEGROUPS_CMAKE_ARGS adds arguments; CMAKE_BUILD_PARALLEL_LEVEL sets the
jobs, default 2). EDGEGROUPS_BUILD_DIR=DIR packages the module of an existing CMake build
tree instead (the ctest of this install uses it).
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def project_version():
    """The version of project(edgegroups VERSION ...) in CMakeLists.txt, the one home."""
    text = (ROOT / "CMakeLists.txt").read_text() if (ROOT / "CMakeLists.txt").exists() else ""
    match = re.search(r"project\(edgegroups VERSION ([0-9.]+)", text)
    return match.group(1) if match else os.environ.get("EDGEGROUPS_VERSION", "0.0.0")


class CMakeBuild(build_ext):
    """Builds the extension with CMake instead of setuptools' compiler driver."""

    def build_extension(self, ext):
        build_dir = os.environ.get("EDGEGROUPS_BUILD_DIR")
        if build_dir:  # packaged as it is: that tree's build is its owner's business
            build_dir = Path(build_dir).resolve()
        else:
            build_dir = ROOT / "build-python" / "cmake"
            configure = ["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
                         "-DEG_BUILD_PYTHON=ON", "-DEG_BUILD_TESTS=OFF", "-DEG_BUILD_BENCH=OFF",
                         "-DPython3_EXECUTABLE=" + sys.executable]
            configure += shlex.split(os.environ.get("EDGEGROUPS_CMAKE_ARGS", ""))
            subprocess.run(configure, check=True)
            jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2")
            subprocess.run(["cmake", "--build", str(build_dir), "--target", "_edgegroups", "-j", jobs], check=True)
        built = sorted((build_dir / "python" / "edgegroups").glob("_edgegroups*.so"))
        if not built:
            raise RuntimeError("no _edgegroups module in {}/python/edgegroups".format(build_dir))
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    version=project_version(),
    packages=["edgegroups"],
    package_dir={"": "python"},
    package_data={"edgegroups": ["__init__.pyi", "py.typed"]},
    ext_modules=[Extension("edgegroups._edgegroups", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": "build-python"}, "egg_info": {"egg_base": "build-python"}},
    zip_safe=False,
)
