"""examples/python/extract_bonsai.py runs headless and draws the mesh (on the bundled
Silicium volume here, to stay fast; the Bonsai is its default)."""

import subprocess
import sys

import numpy as np
from matplotlib.image import imread

from conftest import SILICIUM, SILICIUM_ISO, SOURCE_DIR


def test_example_renders_a_png(tmp_path):
    script = SOURCE_DIR / "examples" / "python" / "extract_bonsai.py"
    result = subprocess.run([sys.executable, str(script), str(SILICIUM.parent), "--volume", SILICIUM.name,
                             "--iso", str(SILICIUM_ISO), "--up", "z", "-o", str(tmp_path / "s.png"),
                             "--mesh", str(tmp_path / "s.ply")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "16016 vertices" in result.stdout  # one per active edge, as plain MC (test_skimage)
    assert "radius ratio min 0.43" in result.stdout and "0 boundary edges" in result.stdout  # the warp: 0.437
    image = imread(tmp_path / "s.png")[:, :, :3]
    assert image.shape == (900, 900, 3)
    drawn = (image < 0.99).any(axis=2)
    assert 0.05 < drawn.mean() < 0.9  # the mesh covers part of the picture
    colour = image[drawn].mean(axis=0)
    assert colour[1] > colour[0] and colour[1] > colour[2]  # shaded green
    assert len(np.unique(image[drawn].round(2), axis=0)) > 20  # shading, not a flat silhouette
    assert (tmp_path / "s.ply").stat().st_size > 0
