// Keyword arguments to library options, with the CLI's names and rules: a mode preset
// (quality or plain, as `edgegroups extract [--plain]`) and every option given
// explicitly on top. python/edgegroups/__init__.py passes every key, None when unset.
#pragma once

#include <pybind11/pybind11.h>

#include "edgegroups/edgegroups.h"

namespace egpy {

namespace py = pybind11;

// Keys: mode ("quality" | "plain"), cell, table, displace, macet, macet_strength,
// macet_max_move, macet_distance, repair, repair_threshold, repair_passes, normals,
// face_groups, threads, box (x0, y0, z0, x1, y1, z1: the samples x0 <= x < x1, likewise y, z).
// Unknown names throw ValueError; the values are checked by the library.
eg::ExtractOptions extract_options(double iso, const py::dict& kwargs);

// Keys: dims (X, Y, Z), dtype (a voxel type name), spacing, origin.
eg::ReadOptions read_options(const py::dict& kwargs);

// A mapping of JSON text to Python objects (json.loads).
py::object json_loads(const std::string& text);

}  // namespace egpy
