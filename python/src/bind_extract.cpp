// extract (an array in memory) and extract_file (files, in core or out of core).
#include <pybind11/stl.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "bridge.h"
#include "options.h"
#include "tools/cli_byte_size.h"

namespace egpy {
namespace {

py::list warnings_of(const eg::ExtractReport& report) {
  py::list out;
  for (const std::string& w : report.warnings) out.append(w);
  return out;
}

// (mesh arrays..., stats, warnings): the mesh as take_mesh, the report as the CLI's
// --stats JSON.
py::tuple extract(const py::array& volume, double iso, const eg::Vec3& spacing, const eg::Vec3& origin,
                  const eg::Mat3& direction, const py::dict& kwargs, const py::object& values, py::object progress) {
  eg::VolumeView view = volume_view(volume, spacing, origin);
  view.direction = direction;
  std::optional<eg::VolumeView> values_view;
  if (!values.is_none()) values_view = volume_view(values.cast<py::array>(), spacing, origin);
  eg::ExtractOptions options = extract_options(iso, kwargs);
  ProgressBridge bridge(std::move(progress));
  options.progress = bridge.callback();
  eg::ExtractReport report;
  eg::Mesh mesh = without_gil(bridge, [&] {
    return eg::extract_measured(view, options, report, values_view ? &*values_view : nullptr);
  });
  return py::make_tuple(take_mesh(std::move(mesh)), json_loads(eg::report_json(report)), warnings_of(report));
}

// As `edgegroups extract IN -o OUT`: out of core when memory_limit or brick is given, or
// for a .vdb input. memory_limit: bytes, or a size such as "512M". One (stats, warnings)
// per isovalue; several need "{iso}" in the output.
py::list extract_file(const std::string& input, const std::string& output, const std::vector<double>& isos,
                      const py::dict& read, const py::dict& kwargs, const py::object& memory_limit,
                      std::optional<std::int64_t> brick, int draco_bits, bool draco, const std::string& values,
                      py::object progress) {
  eg::FileExtraction job;
  job.input = input;
  job.output = output;
  job.read = read_options(read);
  job.options = extract_options(isos.empty() ? 0.0 : isos.front(), kwargs);
  job.isovalues = isos;
  job.values = values;
  job.write.draco_bits = draco_bits;
  job.write.draco = draco;
  job.out_of_core = !memory_limit.is_none() || brick.has_value();
  if (py::isinstance<py::str>(memory_limit)) {
    job.memory_limit = eg::cli::parse_byte_size(memory_limit.cast<std::string>());
  } else if (!memory_limit.is_none()) {
    const auto bytes = memory_limit.cast<long long>();
    if (bytes < 0) throw py::value_error("memory_limit must be a size in bytes (0: none), or a text like '512M'");
    job.memory_limit = std::size_t(bytes);
  }
  job.brick = brick;
  ProgressBridge bridge(std::move(progress));
  job.options.progress = bridge.callback();
  const std::vector<eg::ExtractReport> reports = without_gil(bridge, [&] { return eg::extract_files(job); });
  py::list out;
  for (const eg::ExtractReport& report : reports)
    out.append(py::make_tuple(json_loads(eg::report_json(report)), warnings_of(report)));
  return out;
}

}  // namespace

void bind_extraction(py::module_& m) {
  m.def("extract", &extract, py::arg("volume"), py::arg("iso"), py::arg("spacing"), py::arg("origin"),
        py::arg("direction"), py::arg("options"), py::arg("values"), py::arg("progress"));
  m.def("extract_file", &extract_file, py::arg("input"), py::arg("output"), py::arg("isos"), py::arg("read"),
        py::arg("options"), py::arg("memory_limit"), py::arg("brick"), py::arg("draco_bits"), py::arg("draco"),
        py::arg("values"), py::arg("progress"));
  // What extract sees of an array: its memory (the address proves there is no copy),
  // dims and voxel type. For tests and for checking the axis convention.
  m.def(
      "volume_view",
      [](const py::array& volume) {
        const eg::VolumeView v = volume_view(volume, {1, 1, 1}, {0, 0, 0});
        py::dict out;
        out["data"] = reinterpret_cast<std::uintptr_t>(v.data);
        out["dims"] = py::make_tuple(v.dims[0], v.dims[1], v.dims[2]);
        out["dtype"] = eg::voxel_type_name(v.type);
        return out;
      },
      py::arg("volume"));
}

}  // namespace egpy
