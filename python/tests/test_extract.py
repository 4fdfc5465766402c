"""edgegroups.extract: the same mesh and report as the command line, the modes and
options with the CLI's names, and errors as Python exceptions with the CLI's messages."""

import numpy as np
import pytest

import edgegroups as eg
from conftest import SILICIUM, SILICIUM_ISO, cli_json, run_cli, sphere_volume


def without_timing(stats):
    """The report without what differs from run to run (times) or by input (the path)."""
    stats = dict(stats)
    stats.pop("timing")
    stats["repair"] = {k: v for k, v in stats["repair"].items() if k != "seconds"}
    stats["input"] = {k: v for k, v in stats["input"].items() if k != "path"}
    return stats


@pytest.mark.parametrize("flags,kwargs", [
    ([], {}),
    (["--plain"], {"mode": "plain"}),
    (["--plain", "--table", "edgegroup", "--displace"], {"mode": "plain", "table": "edgegroup", "displace": True}),
    (["--no-repair", "--macet", "transform", "--macet-strength", "0.7"],
     {"repair": False, "macet": "transform", "macet_strength": 0.7}),
    (["--plain", "--macet", "warp", "--macet-distance", "0.35"], {"mode": "plain", "macet": "warp", "macet_distance": 0.35}),
    (["--cell", "kuhn"], {"cell": "kuhn"}),
])
def test_same_mesh_and_stats_as_the_cli(tmp_path, silicium, flags, kwargs):
    volume, spacing, origin = silicium
    run_cli("extract", SILICIUM, "-o", tmp_path / "cli.ply", "--iso", SILICIUM_ISO, "--normals",
            "--stats", tmp_path / "cli.json", "-q", *flags)
    mesh = eg.extract(volume, SILICIUM_ISO, spacing=spacing, origin=origin, normals=True, **kwargs)
    cli_mesh = eg.read_mesh(tmp_path / "cli.ply")
    np.testing.assert_array_equal(mesh.vertices, cli_mesh.vertices)
    np.testing.assert_array_equal(mesh.faces, cli_mesh.faces)
    np.testing.assert_array_equal(mesh.normals, cli_mesh.normals)
    assert without_timing(mesh.stats) == without_timing(cli_json(tmp_path / "cli.json"))
    assert set(mesh.stats["timing"]) == {"seconds", "mvoxels_per_second", "read_seconds", "write_seconds"}


def test_mesh_arrays(silicium):
    volume, spacing, origin = silicium
    mesh = eg.extract(volume, SILICIUM_ISO)
    assert mesh.vertices.dtype == np.float32 and mesh.vertices.shape[1] == 3
    assert mesh.faces.dtype == np.uint32 and mesh.faces.shape[1] == 3
    assert mesh.normals is None and mesh.face_groups is None and mesh.values is None
    assert mesh.stats["vertices"] == len(mesh.vertices) and mesh.stats["triangles"] == len(mesh.faces)
    assert mesh.faces.max() == len(mesh.vertices) - 1
    assert mesh.stats["topology"]["boundary_edges"] == 0  # closed inside the volume
    assert mesh.stats["quality"]["min"] >= 0.35  # the quality mode with the repair pass
    assert mesh.vertices.flags.writeable and mesh.vertices.flags.c_contiguous
    assert repr(mesh) == "Mesh({} vertices, {} triangles, stats)".format(len(mesh.vertices), len(mesh.faces))


def test_face_groups_are_counted_always_and_kept_when_asked(silicium):
    volume = silicium[0]
    plain = eg.extract(volume, SILICIUM_ISO, mode="plain")
    grouped = eg.extract(volume, SILICIUM_ISO, mode="plain", face_groups=True)
    assert plain.face_groups is None
    assert grouped.face_groups.dtype == np.uint8 and grouped.face_groups.shape == (len(grouped.faces),)
    counts = np.bincount(grouped.face_groups, minlength=8).tolist()
    assert counts == grouped.stats["edge_groups"]["histogram"] == plain.stats["edge_groups"]["histogram"]


def test_plain_mode_is_classic_marching_cubes():
    stats = eg.extract(sphere_volume(), 12.0, mode="plain").stats
    assert (stats["table"], stats["cut_policy"]["displace"], stats["cut_policy"]["macet"],
            stats["repair"]["enabled"]) == ("classic", 0.0, "none", False)
    stats = eg.extract(sphere_volume(), 12.0).stats
    assert (stats["table"], stats["cut_policy"]["displace"], stats["cut_policy"]["macet"],
            stats["repair"]["enabled"]) == ("dynamic", 0.3, "warp", True)


def test_spacing_and_origin_place_the_vertices():
    volume = sphere_volume()
    unit = eg.extract(volume, 12.0, mode="plain")
    placed = eg.extract(volume, 12.0, mode="plain", spacing=(0.5, 2.0, 3.0), origin=(10.0, -1.0, 4.0))
    np.testing.assert_allclose(placed.vertices, unit.vertices * [0.5, 2.0, 3.0] + [10.0, -1.0, 4.0], rtol=1e-6)


def test_orientation_is_along_minus_gradient():
    # The distance grows outward, so every triangle's normal points inward (toward the centre).
    mesh = eg.extract(sphere_volume(), 12.0, mode="plain", normals=True)
    v = mesh.vertices[mesh.faces]
    face_normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    centre = np.array([(48 - 1) / 2 + 0.3, (44 - 1) / 2 + 0.3, (40 - 1) / 2 + 0.3])  # (x, y, z)
    inward = centre - v.mean(axis=1)
    assert (np.einsum("ij,ij->i", face_normals, inward) > 0).all()
    assert (np.einsum("ij,ij->i", mesh.normals, centre - mesh.vertices) > 0).all()


def test_isovalue_outside_the_data_warns():
    with pytest.warns(UserWarning, match="outside the data range"):
        mesh = eg.extract(sphere_volume(), 1000.0)
    assert len(mesh.vertices) == 0 and mesh.vertices.shape == (0, 3) and mesh.faces.shape == (0, 3)


@pytest.mark.parametrize("kwargs,error,message", [
    ({"mode": "fast"}, ValueError, "unknown mode 'fast' (use quality or plain)"),
    ({"table": "bourke"}, ValueError, "unknown table 'bourke' (use classic, edgegroup or dynamic)"),
    ({"macet": "full"}, ValueError, "unknown macet 'full' (use none, projection, transform or warp)"),
    ({"cell": "tet"}, ValueError, "unknown cell 'tet' (use cube, kuhn or bcc)"),
    ({"displace": 1.5}, ValueError, "the displacement gain must be in [0, 1)"),
    ({"macet_strength": 0.0}, ValueError, "the Macet strength must be in (0, 1]"),
    ({"repair_passes": 0}, ValueError, "the repair needs at least one pass"),
    ({"threads": -1}, ValueError, "threads must be 0 (all) or positive"),
    ({"cell": "bcc", "macet": "projection"}, ValueError, "Macet"),
    ({"spacing": (1, 0, 1)}, ValueError, "spacing"),
    ({"threads": 1.5}, TypeError, "threads must be an integer"),
    ({"spacing": (1, 1)}, TypeError, "spacing must be three numbers"),
])
def test_bad_arguments_raise_with_the_library_message(kwargs, error, message):
    with pytest.raises(error) as raised:
        eg.extract(sphere_volume((8, 8, 8)), 3.0, **kwargs)
    assert message in str(raised.value)
    assert "\n" not in str(raised.value)


def test_nan_isovalue_is_refused():
    with pytest.raises(ValueError, match="the isovalue must be a finite number"):
        eg.extract(sphere_volume((8, 8, 8)), float("nan"))


def test_only_arrays_are_volumes():
    with pytest.raises(TypeError, match="volume must be a NumPy array"):
        eg.extract([[[0.0]]], 0.5)


def test_tetrahedral_cells_have_their_groups():
    for cell, groups in (("kuhn", 10), ("bcc", 4)):
        mesh = eg.extract(sphere_volume(), 12.0, cell=cell, face_groups=True)
        assert mesh.stats["cell"] == cell
        assert mesh.face_groups.max() < groups
        assert len(mesh.stats["edge_groups"]["histogram"]) == groups
        assert mesh.stats["topology"]["boundary_edges"] == 0


def test_oriented_volume_is_placed_as_extract_file_places_it(tmp_path):
    """A NRRD with mirrored, scaled axes: read_volume(with_direction=True) + extract
    gives the vertices extract_file writes (world = origin + D (index * spacing)), with
    the orientation rule kept under the mirror."""
    volume = sphere_volume((14, 12, 10), dtype=np.float32)  # volume[z, y, x]
    header = ("NRRD0004\ntype: float\ndimension: 3\nsizes: 10 12 14\nencoding: raw\nendian: little\n"
              "space dimension: 3\nspace directions: (-0.7,0,0) (0,0,0.9) (0,1.1,0)\n"
              "space origin: (3,-2,5)\n\n")
    path = tmp_path / "oriented.nrrd"
    path.write_bytes(header.encode() + volume.astype("<f4").tobytes())
    array, spacing, origin, direction = eg.read_volume(path, with_direction=True)
    assert spacing == pytest.approx((0.7, 0.9, 1.1))
    assert origin == (3.0, -2.0, 5.0)
    np.testing.assert_allclose(direction, [[-1, 0, 0], [0, 0, 1], [0, 1, 0]])
    assert len(eg.read_volume(path)) == 3  # the three-tuple stays the default

    mesh = eg.extract(array, 4.0, spacing=spacing, origin=origin, direction=direction, mode="plain", normals=True)
    eg.extract_file(path, tmp_path / "file.ply", 4.0, mode="plain", normals=True)
    written = eg.read_mesh(tmp_path / "file.ply")
    assert mesh.faces.shape == written.faces.shape
    np.testing.assert_array_equal(np.unique(mesh.vertices, axis=0), np.unique(written.vertices, axis=0))
    # x runs along -x, y along +z, z along +y: the box of the sphere's vertices follows.
    axis_aligned = eg.extract(array, 4.0, spacing=spacing, origin=origin, mode="plain")
    lo, hi = axis_aligned.vertices.min(0) - origin, axis_aligned.vertices.max(0) - origin
    np.testing.assert_allclose(mesh.vertices.min(0) - origin, [-hi[0], lo[2], lo[1]], atol=1e-4)
    # Normals point toward decreasing values: inward for a distance field, under the mirror too.
    centre = mesh.vertices.mean(0)
    assert np.all(np.einsum("ij,ij->i", mesh.normals, mesh.vertices - centre) < 0)
    v = mesh.vertices[mesh.faces]
    face_normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.einsum("ij,ij->i", face_normals, v.mean(axis=1) - centre) < 0)
    with pytest.raises(ValueError, match="3x3"):
        eg.extract(array, 4.0, direction=[1, 0, 0])
