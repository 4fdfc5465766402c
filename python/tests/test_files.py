"""Files from Python: read_volume, write_mesh / read_mesh in every format, quality and
groups as the CLI prints them, brick and extract_file out of core, and file errors as
OSError / InvalidInputError with the CLI's messages."""

import json

import numpy as np
import pytest

import edgegroups as eg
from conftest import SILICIUM, SILICIUM_ISO, cli_json, run_cli, sphere_volume


def test_read_volume_gives_z_y_x(silicium):
    volume, spacing, origin = silicium
    assert volume.shape == (34, 34, 98) and volume.dtype == np.uint8 and volume.flags.c_contiguous
    assert spacing == (1.0, 1.0, 1.0) and origin == (0.0, 0.0, 0.0)


def test_read_volume_raw_with_dims_and_overrides(tmp_path):
    volume = np.arange(4 * 5 * 6, dtype=np.int16).reshape(4, 5, 6)  # Z=4, Y=5, X=6
    volume.tofile(tmp_path / "plain.raw")
    read, spacing, origin = eg.read_volume(tmp_path / "plain.raw", dims=(6, 5, 4), dtype=np.int16,
                                           spacing=(1, 2, 3), origin=(4, 5, 6))
    np.testing.assert_array_equal(read, volume)
    assert read.dtype == np.int16 and spacing == (1.0, 2.0, 3.0) and origin == (4.0, 5.0, 6.0)
    assert eg.read_volume(tmp_path / "plain.raw", dims=(6, 5, 4), dtype="short")[0].dtype == np.int16


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".stl", ".drc", ".glb"])
def test_write_and_read_mesh(tmp_path, silicium, suffix):
    mesh = eg.extract(silicium[0], SILICIUM_ISO, normals=True, face_groups=True)
    path = tmp_path / ("m" + suffix)
    if suffix in (".obj", ".stl"):  # what the format cannot carry is left out, with a warning
        with pytest.warns(UserWarning, match="cannot carry"):
            eg.write_mesh(mesh, path)
    else:
        eg.write_mesh(mesh, path, draco=False)  # a .glb with face groups needs plain buffers
    back = eg.read_mesh(str(path))
    assert back.stats is None and back.vertices.dtype == np.float32 and back.faces.dtype == np.uint32
    assert len(back.faces) == len(mesh.faces)
    if suffix in (".ply", ".obj"):  # exact vertex and triangle arrays
        np.testing.assert_array_equal(back.vertices, mesh.vertices)
        np.testing.assert_array_equal(back.faces, mesh.faces)
    if suffix in (".ply", ".glb"):  # exact normals, and the face groups back
        np.testing.assert_array_equal(back.normals, mesh.normals)
        assert np.bincount(back.face_groups).tolist() == np.bincount(mesh.face_groups).tolist()
    if suffix == ".ply":
        np.testing.assert_array_equal(back.face_groups, mesh.face_groups)
    if suffix in (".stl", ".drc", ".glb"):  # welded again / renumbered: compare the surfaces
        assert len(back.vertices) == len(mesh.vertices)
        assert eg.quality(back)["topology"] == eg.quality(mesh)["topology"]
    if suffix == ".drc":  # the face groups, welded, in the decoder's face order
        assert np.bincount(back.face_groups).tolist() == np.bincount(mesh.face_groups).tolist()


def test_write_mesh_takes_any_mesh_like(tmp_path):
    class Triangle:
        vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
        faces = [[0, 1, 2]]
    eg.write_mesh(Triangle(), tmp_path / "t.ply")
    back = eg.read_mesh(tmp_path / "t.ply")
    np.testing.assert_array_equal(back.faces, [[0, 1, 2]])
    # Radius ratio of the right isosceles triangle: (b+c-a)(c+a-b)(a+b-c) / (abc) = 2 sqrt(2) - 2.
    assert eg.quality(Triangle())["quality"]["min"] == pytest.approx(2 * np.sqrt(2) - 2, abs=1e-6)


@pytest.mark.parametrize("faces,message", [
    ([[0, 1, 5]], "vertex"),          # the library's check
    ([[0, 1, -1]], r"outside 0\.\.2\^32-1"),
    ([[0.0, 1.0, 2.0]], "integer vertex indices"),
    ([[0, 1]], "M x 3"),
])
def test_bad_meshes_raise_value_error(tmp_path, faces, message):
    mesh = eg.Mesh(np.zeros((3, 3), dtype=np.float32), np.array(faces))
    with pytest.raises(ValueError, match=message):
        eg.write_mesh(mesh, tmp_path / "bad.ply")
    assert list(tmp_path.iterdir()) == []


def test_quality_is_the_cli_report(tmp_path, silicium):
    volume, spacing, origin = silicium
    mesh = eg.extract(volume, SILICIUM_ISO, mode="plain")
    eg.write_mesh(mesh, tmp_path / "m.ply")
    cli = json.loads(run_cli("quality", tmp_path / "m.ply", "--json", "--volume", SILICIUM, "--iso", SILICIUM_ISO))
    assert eg.quality(mesh, volume, SILICIUM_ISO) == cli
    distance = cli["isovalue_distance"]
    assert distance["samples"] == cli["isovalue_error"]["samples"] and 0 < distance["mean"] < distance["max"]
    without_volume = eg.quality(mesh)
    assert "isovalue_error" not in without_volume and "isovalue_distance" not in without_volume
    assert without_volume["quality"] == mesh.stats["quality"] == cli["quality"]
    with pytest.raises(ValueError, match="both volume and iso"):
        eg.quality(mesh, volume)


@pytest.mark.parametrize("cell", ["cube", "bcc", "kuhn"])
def test_groups_is_the_cli_json(cell):
    cli = json.loads(run_cli("groups", "--json", "--cell", cell, "--samples", 11))
    assert eg.groups(cell, samples=11) == cli
    assert list(eg.groups(cell, samples=11)) == list(cli)


def test_groups_all_and_errors():
    assert list(eg.groups("all", samples=5)) == ["cube", "cube_transformed", "bcc", "kuhn"]
    assert len(eg.groups("all", samples=5)["cube"]) == 8
    with pytest.raises(ValueError, match="unknown cell 'cubic'"):
        eg.groups("cubic")
    with pytest.raises(ValueError):
        eg.groups("cube", samples=1)


def test_brick_and_extract_file_out_of_core_equal_in_core(tmp_path, silicium):
    report = eg.brick(SILICIUM, tmp_path / "s.vdb", brick=32)
    assert report["dims"] == (98, 34, 34) and report["dtype"] == "uint8" and report["bricks"] == 4 * 2 * 2
    assert report["bytes_in"] == 98 * 34 * 34
    in_core = eg.extract(silicium[0], SILICIUM_ISO)
    stats = eg.extract_file(tmp_path / "s.vdb", tmp_path / "s.ply", SILICIUM_ISO, memory_limit="64M")
    assert stats["bricks"]["brick"] == 32 and stats["bricks"]["memory_limit"] == 64 << 20
    assert (stats["triangles"], stats["vertices"]) == (in_core.stats["triangles"], in_core.stats["vertices"])
    assert stats["quality"] == in_core.stats["quality"]
    out = eg.read_mesh(tmp_path / "s.ply")
    assert sorted(map(tuple, out.vertices)) == sorted(map(tuple, in_core.vertices))


def test_brick_without_apron_or_index_is_the_cli_and_extracts_the_same(tmp_path):
    full = eg.brick(SILICIUM, tmp_path / "full.vdb", brick=32)
    bare = eg.brick(SILICIUM, tmp_path / "bare.vdb", brick=32, apron=False, index=False)
    assert full["apron_bytes"] > 0 and bare["apron_bytes"] == 0
    assert bare["bytes_out"] < full["bytes_out"] and bare["grids"] == full["grids"]
    run_cli("brick", SILICIUM, "-o", tmp_path / "cli.vdb", "--brick", "32", "--no-apron", "--no-index", "-q")
    assert (tmp_path / "cli.vdb").read_bytes() == (tmp_path / "bare.vdb").read_bytes()
    for name in ("full", "bare"):
        eg.extract_file(tmp_path / f"{name}.vdb", tmp_path / f"{name}.ply", SILICIUM_ISO, memory_limit="64M")
    assert (tmp_path / "full.ply").read_bytes() == (tmp_path / "bare.ply").read_bytes()


def test_extract_file_in_core_is_the_cli(tmp_path):
    stats = eg.extract_file(SILICIUM, tmp_path / "py.ply", SILICIUM_ISO, mode="plain", face_groups=True)
    run_cli("extract", SILICIUM, "-o", tmp_path / "cli.ply", "--iso", SILICIUM_ISO, "--plain", "--face-groups",
            "--stats", tmp_path / "cli.json", "-q")
    cli = cli_json(tmp_path / "cli.json")
    for key in ("triangles", "vertices", "quality", "topology", "edge_groups", "isovalue_error", "cut_policy"):
        assert stats[key] == cli[key]
    assert "isovalue_distance" not in stats and "isovalue_distance" not in cli  # asked for with --isovalue-distance
    assert stats["input"]["path"] == str(SILICIUM)
    assert (tmp_path / "py.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()


def test_extract_file_memory_limit_forms(tmp_path):
    volume = sphere_volume((40, 40, 40))
    raw = tmp_path / "v_40x40x40_float32.raw"
    volume.tofile(raw)
    a = eg.extract_file(raw, tmp_path / "a.ply", 12.0, memory_limit=64 << 20)
    b = eg.extract_file(raw, tmp_path / "b.ply", 12.0, brick=16)
    assert a["bricks"]["memory_limit"] == 64 << 20 and b["bricks"]["brick"] == 16
    assert a["triangles"] == b["triangles"] == eg.extract(volume, 12.0).stats["triangles"]
    with pytest.raises(ValueError, match="invalid size '12Q'"):
        eg.extract_file(raw, tmp_path / "c.ply", 12.0, memory_limit="12Q")
    with pytest.raises(TypeError, match="memory_limit"):
        eg.extract_file(raw, tmp_path / "c.ply", 12.0, memory_limit=1.5)


def test_file_errors(tmp_path):
    with pytest.raises(OSError, match="missing_4x4x4_uint8.raw"):
        eg.read_volume(tmp_path / "missing_4x4x4_uint8.raw")
    (tmp_path / "short_4x4x4_uint8.raw").write_bytes(b"\0" * 10)
    with pytest.raises(eg.InvalidInputError, match="short_4x4x4_uint8.raw"):
        eg.read_volume(tmp_path / "short_4x4x4_uint8.raw")
    assert issubclass(eg.InvalidInputError, ValueError)
    (tmp_path / "nodims.raw").write_bytes(b"\0" * 64)
    with pytest.raises(ValueError, match="dims"):
        eg.read_volume(tmp_path / "nodims.raw")
    with pytest.raises(ValueError, match="unknown voxel type 'uint7'"):
        eg.read_volume(tmp_path / "x.raw", dims=(4, 4, 4), dtype="uint7")
    mesh = eg.extract(sphere_volume((8, 8, 8)), 3.0)
    with pytest.raises(OSError, match="nodir"):
        eg.write_mesh(mesh, tmp_path / "nodir" / "m.ply")
    with pytest.raises(ValueError, match="m.xyz"):
        eg.write_mesh(mesh, tmp_path / "m.xyz")
    with pytest.raises(OSError):
        eg.read_mesh(tmp_path / "missing.ply")
    with pytest.raises(ValueError, match="must end with .vdb"):
        eg.brick(SILICIUM, tmp_path / "s.ply")
    with pytest.raises(ValueError, match="unknown compression 'lz4'"):
        eg.brick(SILICIUM, tmp_path / "s.vdb", compression="lz4")
    with pytest.raises(OSError, match="nodir"):
        eg.extract_file(SILICIUM, tmp_path / "nodir" / "s.ply", SILICIUM_ISO)
