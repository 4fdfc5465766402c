#include "bridge.h"

namespace egpy {
namespace {

ErrorTypes g_error_types;

}  // namespace

const ErrorTypes& error_types() { return g_error_types; }

void register_errors(py::module_& m) {
  // Named as edgegroups exports them (python/edgegroups/__init__.py).
  g_error_types.cancelled = PyErr_NewExceptionWithDoc(
      "edgegroups.Cancelled", "The progress callback returned False: the work stopped and wrote nothing.",
      PyExc_Exception, nullptr);
  g_error_types.invalid_input = PyErr_NewExceptionWithDoc(
      "edgegroups.InvalidInputError", "A file or array holds malformed, truncated or inconsistent data.",
      PyExc_ValueError, nullptr);
  if (!g_error_types.cancelled || !g_error_types.invalid_input) throw py::error_already_set();
  m.attr("Cancelled") = py::handle(g_error_types.cancelled);
  m.attr("InvalidInputError") = py::handle(g_error_types.invalid_input);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const eg::Error& e) {
      PyObject* type = PyExc_RuntimeError;
      switch (e.code()) {
        case eg::ErrorCode::InvalidArgument:
        case eg::ErrorCode::Unsupported: type = PyExc_ValueError; break;
        case eg::ErrorCode::InvalidInput: type = g_error_types.invalid_input; break;
        case eg::ErrorCode::IoError: type = PyExc_OSError; break;
        case eg::ErrorCode::Cancelled: type = g_error_types.cancelled; break;
        case eg::ErrorCode::Internal: type = PyExc_RuntimeError; break;
      }
      PyErr_SetString(type, e.what());
    }
  });
}

ProgressBridge::ProgressBridge(py::object callable) : callable_(std::move(callable)) {
  if (!callable_.is_none() && !PyCallable_Check(callable_.ptr()))
    throw py::type_error("progress must be a callable taking the fraction done, or None");
  // Python runs signal handlers on the main thread only; elsewhere there is nothing to check.
  const py::module_ threading = py::module_::import("threading");
  check_signals_ = threading.attr("current_thread")().is(threading.attr("main_thread")());
}

eg::ProgressCallback ProgressBridge::callback() {
  if (callable_.is_none() && !check_signals_) return {};
  return [this](double fraction) { return report(fraction); };
}

bool ProgressBridge::report(double fraction) {
  py::gil_scoped_acquire gil;
  if (stopped_) return false;
  try {
    if (check_signals_ && PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (callable_.is_none()) return true;
    const py::object answer = callable_(fraction);
    if (answer.is_none()) return true;
    const int keep_going = PyObject_IsTrue(answer.ptr());
    if (keep_going < 0) throw py::error_already_set();
    return keep_going != 0;
  } catch (py::error_already_set& e) {
    stopped_.emplace(std::move(e));
    return false;
  }
}

void ProgressBridge::raise_if_stopped() {
  if (!stopped_) return;
  py::error_already_set e = std::move(*stopped_);
  stopped_.reset();
  throw e;
}

}  // namespace egpy
