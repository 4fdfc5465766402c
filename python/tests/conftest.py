"""Shared fixtures of the Python suite. ctest sets PYTHONPATH to the built package and
EG_SOURCE_DIR / EG_BINARY_DIR / EG_SHARED_DATA_DIR (python/CMakeLists.txt)."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

SOURCE_DIR = Path(os.environ.get("EG_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY_DIR = Path(os.environ.get("EG_BINARY_DIR", SOURCE_DIR / "build"))
SHARED_DATA_DIR = Path(os.environ.get("EG_SHARED_DATA_DIR", SOURCE_DIR.parent / "shared" / "data"))
SILICIUM = SOURCE_DIR / "data" / "silicium_98x34x34_uint8.raw.gz"
SILICIUM_ISO = 140.5


@pytest.fixture(scope="session")
def silicium():
    """The bundled Silicium volume: (volume[z, y, x] uint8, spacing, origin)."""
    import edgegroups
    return edgegroups.read_volume(SILICIUM)


def sphere_volume(shape=(40, 44, 48), centre=None, dtype=np.float32):
    """Distance from a centre, sampled at volume[z, y, x] (C order): an easy closed surface."""
    z, y, x = np.ogrid[:shape[0], :shape[1], :shape[2]]
    cz, cy, cx = centre if centre is not None else [(n - 1) / 2 + 0.3 for n in shape]
    return np.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2).astype(dtype)


def run_cli(*args):
    """Runs the edgegroups executable of the build; returns its stdout (it must succeed)."""
    result = subprocess.run([str(BINARY_DIR / "edgegroups"), *map(str, args)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result.stdout


def cli_json(path):
    return json.loads(Path(path).read_text())
