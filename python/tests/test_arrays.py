"""NumPy arrays as volumes: used in place (the view's address is the array's), C order as
volume[z, y, x] and F order as volume[x, y, z], every supported dtype, and clear errors
for the arrays that cannot be used without a copy."""

import subprocess
import sys

import numpy as np
import pytest

import edgegroups as eg
from edgegroups import _edgegroups
from conftest import sphere_volume

DTYPES = ["uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64"]


def address(array):
    return array.__array_interface__["data"][0]


def test_c_order_is_used_in_place_as_z_y_x():
    volume = sphere_volume((5, 6, 7))  # Z=5, Y=6, X=7
    view = _edgegroups.volume_view(volume)
    assert view == {"data": address(volume), "dims": (7, 6, 5), "dtype": "float32"}


def test_f_order_is_used_in_place_as_x_y_z():
    volume = np.asfortranarray(np.zeros((7, 6, 5), dtype=np.uint16))  # X=7, Y=6, Z=5
    view = _edgegroups.volume_view(volume)
    assert view == {"data": address(volume), "dims": (7, 6, 5), "dtype": "uint16"}


def test_a_transpose_is_the_same_volume():
    volume = sphere_volume()
    assert _edgegroups.volume_view(volume.T)["data"] == address(volume)
    a = eg.extract(volume, 12.0)
    b = eg.extract(volume.T, 12.0)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)


PEAK_MEMORY_SCRIPT = """
import resource, sys
import numpy as np
import edgegroups as eg
volume = np.ones((256, 1024, 1024), dtype=np.uint8)  # 256 MiB, every page touched
volume = volume if sys.argv[1] == "C" else volume.T
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
mesh = eg.extract(volume, 1.5)  # reads every sample (the value range), makes no surface
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print((after - before) // 1024, len(mesh.faces))
"""


@pytest.mark.parametrize("order", ["C", "F"])
def test_peak_memory_shows_no_copy(order):
    # A copy of the volume would add 256 MiB to the peak resident memory of a fresh process.
    result = subprocess.run([sys.executable, "-c", PEAK_MEMORY_SCRIPT, order], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    growth_mib, faces = map(int, result.stdout.split())
    assert faces == 0
    assert growth_mib < 64


def test_read_only_arrays_are_fine():
    volume = sphere_volume()
    volume.flags.writeable = False
    assert len(eg.extract(volume, 12.0).faces) > 0


@pytest.mark.parametrize("dtype", DTYPES)
def test_every_dtype_gives_the_mesh_of_its_values(dtype):
    # Integer-valued samples inside every type's range: the mesh equals float64's.
    values = np.rint(sphere_volume((20, 22, 24), dtype=np.float64) * 4)  # 0..~80
    reference = eg.extract(values, 30.5, mode="plain", normals=True)
    volume = values.astype(dtype)
    assert _edgegroups.volume_view(volume)["dtype"] == dtype
    mesh = eg.extract(volume, 30.5, mode="plain", normals=True)
    assert mesh.stats["input"]["type"] == dtype
    assert len(mesh.faces) > 1000
    np.testing.assert_array_equal(mesh.vertices, reference.vertices)
    np.testing.assert_array_equal(mesh.faces, reference.faces)
    # Normals are computed in the type's placement precision (float for 8- and 16-bit
    # samples and float32, double otherwise: engine/vertex_placement.h).
    np.testing.assert_allclose(mesh.normals, reference.normals, rtol=0, atol=2e-7)


@pytest.mark.parametrize("dtype", DTYPES)
def test_every_dtype_in_quality_mode(dtype):
    volume = np.rint(sphere_volume((20, 22, 24), dtype=np.float64) * 4).astype(dtype)
    mesh = eg.extract(volume, 30.5)
    assert mesh.stats["quality"]["min"] >= 0.35 and mesh.stats["topology"]["boundary_edges"] == 0


@pytest.mark.parametrize("array,message", [
    (np.zeros((4, 4, 4), dtype=np.int64), "unsupported volume dtype int64"),
    (np.zeros((4, 4, 4), dtype=bool), "unsupported volume dtype bool"),
    (np.zeros((4, 4, 4), dtype=np.complex64), "unsupported volume dtype complex64"),
    (np.zeros((4, 4, 4), dtype=">u2" if np.little_endian else "<u2"), "native byte order"),
    (np.zeros((4, 4), dtype=np.float32), "the volume must be a 3-D array, got 2-D"),
    (np.zeros((4, 4, 4, 1), dtype=np.float32), "the volume must be a 3-D array, got 4-D"),
    (np.zeros((4, 4, 8), dtype=np.float32)[:, :, ::2], "the volume must be C- or F-contiguous"),
    (np.frombuffer(b"\0" * 257, dtype=np.uint8)[1:].view(np.float32).reshape(4, 4, 4), "not aligned"),
    (np.zeros((0, 4, 4), dtype=np.float32), "dims"),
])
def test_unusable_arrays_raise_value_error(array, message):
    with pytest.raises(ValueError) as raised:
        eg.extract(array, 0.5)
    assert message in str(raised.value)
