#include "options.h"

#include <pybind11/stl.h>

#include <array>
#include <optional>
#include <string>

namespace egpy {
namespace {

// The value of kwargs[key] as T, nullopt when missing or None; TypeError naming the key
// and what it expects otherwise.
template <class T>
std::optional<T> get(const py::dict& kwargs, const char* key, const char* expected) {
  if (!kwargs.contains(key)) return std::nullopt;
  const py::object value = kwargs[key];
  if (value.is_none()) return std::nullopt;
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(key) + " must be " + expected + ", got " +
                         std::string(py::str(py::repr(value))));
  }
}

template <class Enum>
Enum named(const py::dict& kwargs, const char* key, std::optional<Enum> (*parse)(std::string_view),
           const char* names, Enum fallback) {
  const std::optional<std::string> name = get<std::string>(kwargs, key, "a name");
  if (!name) return fallback;
  const std::optional<Enum> value = parse(*name);
  if (!value) throw py::value_error("unknown " + std::string(key) + " '" + *name + "' (use " + names + ")");
  return *value;
}

}  // namespace

eg::ExtractOptions extract_options(double iso, const py::dict& kw) {
  const eg::Cell cell = named(kw, "cell", eg::parse_cell, "cube, kuhn or bcc", eg::Cell::Cube);
  const std::string mode = get<std::string>(kw, "mode", "a name").value_or("quality");
  if (mode != "quality" && mode != "plain")
    throw py::value_error("unknown mode '" + mode + "' (use quality or plain)");
  eg::ExtractOptions o = mode == "plain" ? eg::ExtractOptions::plain(iso, cell) : eg::ExtractOptions::quality(iso, cell);
  o.table = named(kw, "table", eg::parse_table, "classic, edgegroup or dynamic", o.table);
  o.macet = named(kw, "macet", eg::parse_macet, "none, projection, transform or warp", o.macet);
  o.displace = get<double>(kw, "displace", "a number").value_or(o.displace);
  o.macet_strength = get<double>(kw, "macet_strength", "a number").value_or(o.macet_strength);
  o.macet_max_move = get<double>(kw, "macet_max_move", "a number").value_or(o.macet_max_move);
  o.macet_distance = get<double>(kw, "macet_distance", "a number").value_or(o.macet_distance);
  o.repair = get<bool>(kw, "repair", "True or False").value_or(o.repair);
  o.repair_threshold = get<double>(kw, "repair_threshold", "a number").value_or(o.repair_threshold);
  o.repair_passes = get<int>(kw, "repair_passes", "an integer").value_or(o.repair_passes);
  o.normals = get<bool>(kw, "normals", "True or False").value_or(false);
  o.face_groups = get<bool>(kw, "face_groups", "True or False").value_or(false);
  o.threads = get<int>(kw, "threads", "an integer").value_or(0);
  if (const auto box = get<std::array<std::int64_t, 6>>(kw, "box", "six integers (x0, y0, z0, x1, y1, z1)"))
    o.box = eg::IndexBox{{(*box)[0], (*box)[1], (*box)[2]}, {(*box)[3], (*box)[4], (*box)[5]}};
  return o;
}

eg::ReadOptions read_options(const py::dict& kw) {
  eg::ReadOptions o;
  o.dims = get<eg::Dims>(kw, "dims", "three integers (X, Y, Z)");
  if (const std::optional<std::string> type = get<std::string>(kw, "dtype", "a name")) {
    o.type = eg::parse_voxel_type(*type);
    if (!o.type)
      throw py::value_error("unknown voxel type '" + *type +
                            "' (use uint8, int8, uint16, int16, uint32, int32, float32, float64)");
  }
  o.spacing = get<eg::Vec3>(kw, "spacing", "three numbers (x, y, z)");
  o.origin = get<eg::Vec3>(kw, "origin", "three numbers (x, y, z)");
  return o;
}

py::object json_loads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

}  // namespace egpy
