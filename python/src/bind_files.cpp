// Files: volumes and meshes read and written, volumes converted to bricked .vdb.
#include <pybind11/stl.h>

#include <string>

#include "arrays.h"
#include "bindings.h"
#include "bridge.h"
#include "io/vdb_volume.h"
#include "options.h"

namespace egpy {
namespace {

// (volume[z, y, x], spacing, origin, direction): direction row-major, column a the
// unit direction of index axis a (edgegroups.h).
py::tuple read_volume(const std::string& path, const py::dict& read) {
  const eg::ReadOptions options = read_options(read);
  eg::Volume volume = without_gil([&] { return eg::read_volume(path, options); });
  const eg::Vec3 spacing = volume.spacing, origin = volume.origin;
  const eg::Mat3 direction = volume.direction;
  return py::make_tuple(take_volume(std::move(volume)), spacing, origin, direction);
}

void write_mesh(const std::string& path, const py::array_t<float, py::array::c_style>& vertices,
                const py::array_t<std::uint32_t, py::array::c_style>& faces, const py::object& normals,
                const py::object& face_groups, const py::object& values, int draco_bits, bool draco) {
  const eg::Mesh mesh = copy_mesh(vertices, faces, normals, face_groups, values);
  eg::MeshWriteOptions options;
  options.draco_bits = draco_bits;
  options.draco = draco;
  without_gil([&] {
    eg::write_mesh(path, mesh, options);
    return 0;
  });
}

// What the format of `path` carries: {"format", "normals", "values", "face_groups"}.
py::dict format_carries(const std::string& path, bool draco) {
  eg::MeshWriteOptions options;
  options.draco = draco;
  const eg::MeshFormatInfo f = eg::mesh_format_carries(path, options);
  py::dict out;
  out["format"] = f.name;
  out["normals"] = f.normals;
  out["values"] = f.values;
  out["face_groups"] = f.face_groups;
  return out;
}

py::tuple read_mesh(const std::string& path) {
  return take_mesh(without_gil([&] { return eg::read_mesh(path); }));
}

// What `edgegroups brick` prints, as a dict.
py::dict brick(const std::string& input, const std::string& output, const py::dict& read, std::int64_t brick,
               const std::string& compression, bool apron, bool index, py::object progress) {
  eg::io::VdbWriteOptions options;
  options.brick = brick;
  options.apron = apron;
  options.index = index;
  const auto c = eg::io::parse_vdb_compression(compression);
  if (!c) throw py::value_error("unknown compression '" + compression + "' (use blosc, zip or none)");
  options.compression = *c;
  const eg::ReadOptions read_opts = read_options(read);
  ProgressBridge bridge(std::move(progress));
  const eg::ProgressCallback callback = bridge.callback();
  const eg::io::VdbWriteReport r =
      without_gil(bridge, [&] { return eg::io::convert_to_vdb(input, read_opts, output, options, callback); });
  py::dict out;
  out["dims"] = py::make_tuple(r.dims[0], r.dims[1], r.dims[2]);
  out["dtype"] = eg::voxel_type_name(r.type);
  out["brick"] = brick;
  out["bricks"] = r.bricks;
  out["grids"] = r.grids;
  out["tile"] = r.tile;
  out["leaves"] = r.leaves;
  out["tiles"] = r.tiles;
  out["bytes_in"] = r.bytes_in;
  out["bytes_out"] = r.bytes_out;
  out["seconds"] = r.seconds;
  out["mb_per_second"] = r.mb_per_second;
  out["apron_bytes"] = r.apron_bytes;
  return out;
}

}  // namespace

void bind_files(py::module_& m) {
  m.def("read_volume", &read_volume, py::arg("path"), py::arg("read"));
  m.def("write_mesh", &write_mesh, py::arg("path"), py::arg("vertices"), py::arg("faces"), py::arg("normals"),
        py::arg("face_groups"), py::arg("values"), py::arg("draco_bits"), py::arg("draco"));
  m.def("format_carries", &format_carries, py::arg("path"), py::arg("draco"));
  m.def("read_mesh", &read_mesh, py::arg("path"));
  m.def("brick", &brick, py::arg("input"), py::arg("output"), py::arg("read"), py::arg("brick"),
        py::arg("compression"), py::arg("apron"), py::arg("index"), py::arg("progress"));
}

}  // namespace egpy
