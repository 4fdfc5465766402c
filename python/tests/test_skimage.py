"""Plain mode against scikit-image's Marching Cubes on the same volume, once skimage's
(z, y, x) index order is mapped to our (x, y, z) (the axis convention of edgegroups'
docstring): the same vertex set, one vertex per active grid edge at the same linear cut
point. skimage's "lorensen" method is classic Marching Cubes: exactly our vertices.
Its "lewiner" method (Marching Cubes 33) also adds a vertex inside some ambiguous cells:
ours are its vertices on grid edges. Triangulations differ (other tables), so only
vertices are compared."""

import numpy as np
import pytest
from scipy.spatial import cKDTree
from skimage.measure import marching_cubes

import edgegroups as eg
from conftest import SILICIUM_ISO, sphere_volume


def skimage_vertices(volume, iso, spacing_xyz, method):
    """skimage on volume[z, y, x]: its spacing and vertices are in index order (z, y, x)."""
    verts, _, _, _ = marching_cubes(volume, iso, spacing=tuple(spacing_xyz[::-1]), method=method)
    return np.unique(verts[:, ::-1], axis=0)  # lorensen repeats shared vertices


def matched(ours, theirs, tolerance=1e-5):
    """Which of theirs have one of ours within tolerance; every one of ours must have one."""
    distance, index = cKDTree(theirs).query(ours)
    assert distance.max() < tolerance
    assert len(np.unique(index)) == len(ours)  # one to one
    found = np.zeros(len(theirs), dtype=bool)
    found[index] = True
    return found


def on_grid_edges(points, spacing):
    """Points with at least two coordinates on grid planes (origin 0)."""
    index = points / np.asarray(spacing)
    return (np.abs(index - np.round(index)) < 1e-4).sum(axis=1) >= 2


def compare(volume_for_us, volume_zyx, iso, spacing):
    ours = eg.extract(volume_for_us, iso, spacing=spacing, mode="plain").vertices
    lorensen = skimage_vertices(volume_zyx, iso, spacing, "lorensen")
    assert len(lorensen) == len(ours) and matched(ours, lorensen).all()
    lewiner = skimage_vertices(volume_zyx, iso, spacing, "lewiner")
    found = matched(ours, lewiner)
    assert not on_grid_edges(lewiner[~found], spacing).any()  # the rest are cell-interior points
    return len(ours), len(lewiner)


def test_silicium_same_vertices_as_skimage(silicium):
    volume = silicium[0]
    ours, lewiner = compare(volume, volume, SILICIUM_ISO, (1.0, 1.0, 1.0))
    assert (ours, lewiner) == (16016, 16032)


@pytest.mark.parametrize("order", ["C", "F"])
def test_anisotropic_float_volume_same_vertices_as_skimage(order):
    volume = sphere_volume((30, 36, 41), dtype=np.float64)  # volume[z, y, x]
    # An F-ordered array is volume[x, y, z]: the transpose is the same memory and volume.
    ours, _ = compare(volume if order == "C" else volume.T, volume, 11.3, (0.5, 0.75, 1.25))
    assert ours > 2000
