// How C++ work runs under Python: with the GIL released, progress and Ctrl-C reaching the
// caller's thread, and eg::Error turned into the Python exception that names its kind.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <utility>

#include "edgegroups/edgegroups.h"

namespace egpy {

namespace py = pybind11;

// The module's own exception types (edgegroups.Cancelled, edgegroups.InvalidInputError),
// created once by register_errors.
struct ErrorTypes {
  PyObject* cancelled = nullptr;      // Exception: a progress callback returned False
  PyObject* invalid_input = nullptr;  // ValueError: malformed, truncated or inconsistent data
};
const ErrorTypes& error_types();

// Adds the exception types to the module and translates eg::Error:
// InvalidArgument, Unsupported -> ValueError; InvalidInput -> InvalidInputError (a
// ValueError); IoError -> OSError; Cancelled -> Cancelled; Internal -> RuntimeError;
// always with the library's one-line message.
void register_errors(py::module_& m);

// A Python progress callable seen from C++. The library calls the callback on the
// thread that started the work, which has released the GIL: the bridge takes the GIL,
// checks for Ctrl-C (on the main thread), then calls the callable, if any. Ctrl-C, an
// exception in the callable or a return value that is false but not None cancels; the
// exception (KeyboardInterrupt for Ctrl-C) is kept and re-raised by raise_if_stopped.
class ProgressBridge {
 public:
  explicit ProgressBridge(py::object callable);
  ProgressBridge(const ProgressBridge&) = delete;
  ProgressBridge& operator=(const ProgressBridge&) = delete;

  // The callback to hand to the library (empty when there is nothing to call or check).
  // It refers to this bridge, which must outlive the work.
  eg::ProgressCallback callback();
  // Re-raises the exception that stopped the work, if one did. GIL held.
  void raise_if_stopped();

 private:
  bool report(double fraction);

  py::object callable_;
  bool check_signals_ = false;
  std::optional<py::error_already_set> stopped_;
};

// Runs work() with the GIL released and returns its result. An exception the bridge
// kept (KeyboardInterrupt, or one raised by the progress callable) is raised in place of
// the library's Error(Cancelled) and even when the work finished.
template <class Work>
auto without_gil(ProgressBridge& bridge, Work&& work) {
  std::optional<decltype(work())> result;
  try {
    py::gil_scoped_release release;
    result.emplace(work());
  } catch (...) {
    bridge.raise_if_stopped();
    throw;
  }
  bridge.raise_if_stopped();
  return std::move(*result);
}

// The same for work that reports no progress.
template <class Work>
auto without_gil(Work&& work) {
  py::gil_scoped_release release;
  return work();
}

}  // namespace egpy
