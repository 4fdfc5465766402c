#include "arrays.h"

#include <string>

namespace egpy {
namespace {

constexpr eg::VoxelType kVoxelTypes[] = {eg::VoxelType::UInt8,  eg::VoxelType::Int8,    eg::VoxelType::UInt16,
                                         eg::VoxelType::Int16,  eg::VoxelType::UInt32,  eg::VoxelType::Int32,
                                         eg::VoxelType::Float32, eg::VoxelType::Float64};

// The voxel type of a dtype equivalent to one of ours in native byte order.
std::optional<eg::VoxelType> voxel_type_of(const py::dtype& dtype) {
  const auto& api = py::detail::npy_api::get();
  for (eg::VoxelType t : kVoxelTypes)
    if (api.PyArray_EquivTypes_(dtype.ptr(), numpy_dtype(t).ptr())) return t;
  return std::nullopt;
}

std::string dtype_text(const py::dtype& dtype) { return dtype.attr("__str__")().cast<std::string>(); }

}  // namespace

py::dtype numpy_dtype(eg::VoxelType type) {
  switch (type) {
    case eg::VoxelType::UInt8: return py::dtype::of<std::uint8_t>();
    case eg::VoxelType::Int8: return py::dtype::of<std::int8_t>();
    case eg::VoxelType::UInt16: return py::dtype::of<std::uint16_t>();
    case eg::VoxelType::Int16: return py::dtype::of<std::int16_t>();
    case eg::VoxelType::UInt32: return py::dtype::of<std::uint32_t>();
    case eg::VoxelType::Int32: return py::dtype::of<std::int32_t>();
    case eg::VoxelType::Float32: return py::dtype::of<float>();
    case eg::VoxelType::Float64: return py::dtype::of<double>();
  }
  throw eg::Error(eg::ErrorCode::Internal, "unknown voxel type");
}

eg::VolumeView volume_view(const py::array& volume, const eg::Vec3& spacing, const eg::Vec3& origin) {
  if (volume.ndim() != 3)
    throw py::value_error("the volume must be a 3-D array, got " + std::to_string(volume.ndim()) + "-D");
  const std::optional<eg::VoxelType> type = voxel_type_of(volume.dtype());
  if (!type)
    throw py::value_error("unsupported volume dtype " + dtype_text(volume.dtype()) +
                          " (use uint8, int8, uint16, int16, uint32, int32, float32 or float64, native byte order)");
  const int flags = volume.flags();
  if (!(flags & py::detail::npy_api::NPY_ARRAY_ALIGNED_))
    throw py::value_error("the volume is not aligned in memory (np.require(volume, requirements='CA') copies it)");
  const bool c_order = flags & py::array::c_style;
  if (!c_order && !(flags & py::array::f_style))
    throw py::value_error("the volume must be C- or F-contiguous (np.ascontiguousarray(volume) copies it)");
  // x is the fastest axis in memory: the last of a C-ordered array, the first of an F-ordered one.
  const auto n = [&](int axis) { return std::int64_t(volume.shape(axis)); };
  const eg::Dims dims = c_order ? eg::Dims{n(2), n(1), n(0)} : eg::Dims{n(0), n(1), n(2)};
  return {volume.data(), dims, *type, spacing, origin};
}

py::array take_volume(eg::Volume&& volume) {
  const eg::Dims d = volume.dims;
  return take_buffer(std::move(volume.bytes), numpy_dtype(volume.type), {d[2], d[1], d[0]});
}

py::tuple take_mesh(eg::Mesh&& mesh) {
  const auto v = py::ssize_t(mesh.vertex_count()), t = py::ssize_t(mesh.triangle_count());
  const bool normals = !mesh.normals.empty(), groups = !mesh.face_groups.empty(), values = !mesh.values.empty();
  return py::make_tuple(take_buffer(std::move(mesh.positions), {v, 3}), take_buffer(std::move(mesh.triangles), {t, 3}),
                        normals ? py::object(take_buffer(std::move(mesh.normals), {v, 3})) : py::none(),
                        groups ? py::object(take_buffer(std::move(mesh.face_groups), {t})) : py::none(),
                        values ? py::object(take_buffer(std::move(mesh.values), {v})) : py::none());
}

namespace {

template <class T>
eg::Buffer<T> copy_buffer(const py::array_t<T, py::array::c_style>& a) {
  return eg::Buffer<T>(a.data(), a.data() + a.size());
}

}  // namespace

eg::Mesh copy_mesh(const py::array_t<float, py::array::c_style>& vertices,
                   const py::array_t<std::uint32_t, py::array::c_style>& faces, const py::object& normals,
                   const py::object& face_groups, const py::object& values) {
  eg::Mesh mesh;
  mesh.positions = copy_buffer(vertices);
  mesh.triangles = copy_buffer(faces);
  if (!normals.is_none()) mesh.normals = copy_buffer(normals.cast<py::array_t<float, py::array::c_style>>());
  if (!face_groups.is_none())
    mesh.face_groups = copy_buffer(face_groups.cast<py::array_t<std::uint8_t, py::array::c_style>>());
  if (!values.is_none()) mesh.values = copy_buffer(values.cast<py::array_t<float, py::array::c_style>>());
  return mesh;
}

}  // namespace egpy
