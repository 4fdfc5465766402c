"""`pip install --no-build-isolation` of the package into a virtual environment made
with --system-site-packages, offline (--no-index), from a copy of the packaging files.
The module is the build tree's (EDGEGROUPS_BUILD_DIR, setup.py) so that the test does not
compile the library again; the full build from source is the same command without it
(README, "Python")."""

import os
import shutil
import subprocess
import sys

import pytest

from conftest import BINARY_DIR, SOURCE_DIR

CHECK = """
import sys, numpy as np, edgegroups as eg
z, y, x = np.indices((20, 20, 20))
mesh = eg.extract(np.sqrt((x - 9.7)**2 + (y - 9.6)**2 + (z - 9.5)**2).astype(np.float32), 6.0)
print(eg.__file__, eg.__version__, len(mesh.faces), mesh.stats["topology"]["boundary_edges"])
"""


def run(args, **kwargs):
    result = subprocess.run(list(map(str, args)), capture_output=True, text=True, **kwargs)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


@pytest.mark.skipif(not list((BINARY_DIR / "python" / "edgegroups").glob("_edgegroups*.so")),
                    reason="no built module in the build tree")
def test_pip_install_into_a_venv(tmp_path):
    source = tmp_path / "source"
    for name in ("setup.py", "pyproject.toml", "README.md", "CMakeLists.txt"):
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(SOURCE_DIR / name, source / name)
    shutil.copytree(SOURCE_DIR / "python" / "edgegroups", source / "python" / "edgegroups",
                    ignore=shutil.ignore_patterns("__pycache__"))
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", "--system-site-packages", venv])
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(EDGEGROUPS_BUILD_DIR=str(BINARY_DIR), PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    run([venv / "bin" / "pip", "install", "--no-build-isolation", "--no-index", source], env=env, cwd=tmp_path)

    installed, version, faces, boundary = run([venv / "bin" / "python", "-c", CHECK], env=env,
                                              cwd=tmp_path).split()
    assert installed.startswith(str(venv)) and int(faces) > 0 and boundary == "0"
    package = os.path.dirname(installed)
    assert {"__init__.py", "__init__.pyi", "py.typed"} <= set(os.listdir(package))
    metadata = run([venv / "bin" / "python", "-c", "import importlib.metadata as m; print(m.version('edgegroups'))"],
                   env=env, cwd=tmp_path)
    assert metadata.strip() == version
