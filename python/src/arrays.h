// NumPy arrays to the library's volumes and meshes and back.
//
// The axis convention (README, "Python"): x is the fastest axis in memory, as in
// eg::VolumeView. A C-contiguous array is volume[z, y, x] (shape (Z, Y, X), NumPy's
// default and what read_volume returns), an F-contiguous one volume[x, y, z] (shape
// (X, Y, Z), e.g. volume.T or nibabel's arrays): the same memory either way, used in
// place. Every (x, y, z) triple (spacing, origin, dims, vertices, normals) is x first.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <optional>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace egpy {

namespace py = pybind11;

// A view of the array's memory (no copy). Throws ValueError unless the array is 3-D,
// C- or F-contiguous, aligned and of a supported dtype in native byte order.
eg::VolumeView volume_view(const py::array& volume, const eg::Vec3& spacing, const eg::Vec3& origin);

py::dtype numpy_dtype(eg::VoxelType type);

// An array of the given (C-ordered) shape that owns the buffer (moved, not copied).
template <class T>
py::array take_buffer(eg::Buffer<T>&& buffer, const py::dtype& dtype, std::vector<py::ssize_t> shape) {
  auto* owner = new eg::Buffer<T>(std::move(buffer));
  const py::capsule base(owner, [](void* p) { delete static_cast<eg::Buffer<T>*>(p); });
  return py::array(dtype, std::move(shape), owner->data(), base);
}
template <class T>
py::array take_buffer(eg::Buffer<T>&& buffer, std::vector<py::ssize_t> shape) {
  return take_buffer(std::move(buffer), py::dtype::of<T>(), std::move(shape));
}

// The volume's samples as a C-ordered array of shape (Z, Y, X) that owns them.
py::array take_volume(eg::Volume&& volume);

// (vertices N x 3 float32, faces M x 3 uint32, normals N x 3 float32 or None, face_groups
// M uint8 or None, values N float32 or None), owning the mesh's buffers.
py::tuple take_mesh(eg::Mesh&& mesh);

// A mesh copied from arrays of exactly those types (python/edgegroups/__init__.py
// converts); normals, face_groups and values may be None. The library checks the indices.
eg::Mesh copy_mesh(const py::array_t<float, py::array::c_style>& vertices,
                   const py::array_t<std::uint32_t, py::array::c_style>& faces, const py::object& normals,
                   const py::object& face_groups, const py::object& values);

}  // namespace egpy
