// edgegroups._edgegroups: the C++ library under the Python package edgegroups.
#include "bindings.h"
#include "bridge.h"
#include "edgegroups/edgegroups.h"

PYBIND11_MODULE(_edgegroups, m) {
  m.doc() = "The C++ side of the edgegroups package: use the functions of `edgegroups` instead.";
  egpy::register_errors(m);
  egpy::bind_extraction(m);
  egpy::bind_files(m);
  egpy::bind_analysis(m);
  m.attr("__version__") = eg::version();
}
