"""What a newcomer takes to other tools from Python: per-vertex values, regions of interest,
several isovalues, glTF (.glb) files, and options a format cannot carry refused or warned
about; the progress of a file run over all its stages."""

import numpy as np
import pytest

import edgegroups as eg
from conftest import SILICIUM, SILICIUM_ISO, run_cli, sphere_volume


def test_values_are_trilinear_at_the_vertices():
    volume = sphere_volume()
    z, y, x = np.indices(volume.shape)
    linear = (2.0 * x - 3.0 * y + 0.5 * z).astype(np.float64)  # trilinear interpolation reproduces it
    spacing, origin = (0.5, 1.5, 2.0), (1.0, -2.0, 3.0)
    for mode in ("plain", "quality"):
        mesh = eg.extract(volume, 12.0, spacing=spacing, origin=origin, mode=mode, values=linear)
        assert mesh.values.dtype == np.float32 and mesh.values.shape == (len(mesh.vertices),)
        index = (mesh.vertices - np.array(origin)) / np.array(spacing)  # (x, y, z) index coordinates
        expected = 2.0 * index[:, 0] - 3.0 * index[:, 1] + 0.5 * index[:, 2]
        np.testing.assert_allclose(mesh.values, expected, atol=1e-3)
    # The volume itself at plain vertices: the isovalue (up to the cut-point clamp).
    mesh = eg.extract(volume, 12.0, mode="plain", values=volume)
    assert np.abs(mesh.values - 12.0).max() < 2e-3
    with pytest.raises(ValueError, match="shape"):
        eg.extract(volume, 12.0, values=volume[1:])


def test_values_reach_every_format_that_carries_them(tmp_path):
    volume = sphere_volume()
    mesh = eg.extract(volume, 12.0, values=volume * 2)
    for name, kwargs in (("m.ply", {}), ("m.drc", {}), ("m.glb", {}), ("p.glb", {"draco": False})):
        eg.write_mesh(mesh, tmp_path / name, **kwargs)
        back = eg.read_mesh(tmp_path / name)
        assert back.values is not None and len(back.values) == len(back.vertices), name
        # Values are never quantized: the same set of numbers.
        np.testing.assert_array_equal(np.sort(back.values), np.sort(mesh.values))
    with pytest.warns(UserWarning, match="OBJ cannot carry values"):
        eg.write_mesh(mesh, tmp_path / "m.obj")
    assert eg.read_mesh(tmp_path / "m.obj").values is None


def test_box_is_part_of_the_whole_mesh(silicium):
    volume = silicium[0]
    whole = eg.extract(volume, SILICIUM_ISO)
    part = eg.extract(volume, SILICIUM_ISO, box=(10, 3, 5, 61, 30, 22))
    same = eg.extract(volume, SILICIUM_ISO, box=((10, 3, 5), (61, 30, 22)))
    np.testing.assert_array_equal(part.vertices, same.vertices)
    assert 0 < len(part.faces) < len(whole.faces)
    # Every triangle of the part is a triangle of the whole mesh, at the same positions.
    def triangles(mesh):
        return {tuple(map(tuple, corners)) for corners in mesh.vertices[mesh.faces].tolist()}
    assert triangles(part) <= triangles(whole)
    lo, hi = part.vertices.min(axis=0), part.vertices.max(axis=0)  # Macet moves vertices by half a cell at most
    assert (lo >= np.array([10, 3, 5]) - 0.5).all() and (hi <= np.array([60, 29, 21]) + 0.5).all()
    assert part.stats["box"] == {"lo": [10, 3, 5], "hi": [61, 30, 22]}
    with pytest.raises(ValueError, match="at least two samples"):
        eg.extract(volume, SILICIUM_ISO, box=(0, 0, 0, 99, 34, 34))
    with pytest.raises(TypeError, match="box must be"):
        eg.extract(volume, SILICIUM_ISO, box=(0, 0, 0))


def test_several_isovalues(silicium, tmp_path):
    volume = silicium[0]
    meshes = eg.extract(volume, [100, SILICIUM_ISO], mode="plain")
    assert isinstance(meshes, list) and len(meshes) == 2
    for mesh, iso in zip(meshes, [100, SILICIUM_ISO]):
        alone = eg.extract(volume, iso, mode="plain")
        np.testing.assert_array_equal(mesh.vertices, alone.vertices)
        assert mesh.stats["isovalue"] == iso
    seen = []
    reports = eg.extract_file(SILICIUM, tmp_path / "s_{iso}.ply", [100, SILICIUM_ISO], progress=seen.append)
    assert [r["isovalue"] for r in reports] == [100, SILICIUM_ISO]
    assert (tmp_path / "s_100.ply").exists() and (tmp_path / "s_140.5.ply").exists()
    assert seen == sorted(seen) and seen[-1] == 1.0 and seen[0] < 0.5  # from the read to the last write
    with pytest.raises(ValueError, match=r"\{iso\}"):
        eg.extract_file(SILICIUM, tmp_path / "one.ply", [100, SILICIUM_ISO])


def test_glb_from_extract_file(tmp_path):
    stats = eg.extract_file(SILICIUM, tmp_path / "d.glb", SILICIUM_ISO, normals=True, values=SILICIUM)
    assert stats["values"] == {"path": str(SILICIUM)}
    eg.extract_file(SILICIUM, tmp_path / "p.glb", SILICIUM_ISO, normals=True, draco=False, face_groups=True)
    draco, plain = (tmp_path / "d.glb").read_bytes(), (tmp_path / "p.glb").read_bytes()
    assert draco[:4] == b"glTF" and b"KHR_draco_mesh_compression" in draco and b"KHR_draco" not in plain
    d, p = eg.read_mesh(tmp_path / "d.glb"), eg.read_mesh(tmp_path / "p.glb")
    assert len(d.faces) == len(p.faces) == stats["triangles"]
    # Vertices are among the isovalue error's samples: their values lie in its range.
    error = stats["isovalue_error"]
    assert error["min"] - 1e-3 <= (d.values - SILICIUM_ISO).min() and (d.values - SILICIUM_ISO).max() <= error["max"] + 1e-3
    assert p.face_groups is not None and d.face_groups is None
    # The CLI writes the same plain file.
    run_cli("extract", SILICIUM, "-o", tmp_path / "cli.glb", "--iso", SILICIUM_ISO, "-q", "--normals", "--no-draco",
            "--face-groups")
    assert (tmp_path / "cli.glb").read_bytes() == plain


def test_options_a_format_cannot_carry(tmp_path, silicium):
    with pytest.raises(ValueError, match="STL cannot carry normals"):
        eg.extract_file(SILICIUM, tmp_path / "m.stl", SILICIUM_ISO, normals=True)
    with pytest.raises(ValueError, match="glTF with Draco cannot carry face groups"):
        eg.extract_file(SILICIUM, tmp_path / "m.glb", SILICIUM_ISO, face_groups=True)
    mesh = eg.extract(silicium[0], SILICIUM_ISO, face_groups=True)
    with pytest.raises(ValueError, match="need plain buffers"):
        eg.write_mesh(mesh, tmp_path / "m.glb")
    assert list(tmp_path.iterdir()) == []
