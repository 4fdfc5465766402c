// The parts of the extension module edgegroups._edgegroups, one file each. The module
// is the thin layer under python/edgegroups/__init__.py, which owns the documented
// signatures, defaults and the Mesh class.
#pragma once

#include <pybind11/pybind11.h>

namespace egpy {

namespace py = pybind11;

void bind_extraction(py::module_& m);  // bind_extract.cpp: extract, extract_file, volume_view
void bind_files(py::module_& m);       // bind_files.cpp: read_volume, write_mesh, read_mesh, brick
void bind_analysis(py::module_& m);    // bind_analysis.cpp: quality, group_table

}  // namespace egpy
