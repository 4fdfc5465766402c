// How the volume readers report bad input: one line, "PATH: problem", in an eg::Error.
#pragma once

#include <new>
#include <string>
#include <system_error>

#include "edgegroups/edgegroups.h"

namespace eg::io {

[[noreturn]] inline void fail(ErrorCode code, const std::string& path, const std::string& problem) {
  throw Error(code, path + ": " + problem);
}

// "No such file or directory" for ENOENT, ...
inline std::string errno_text(int err) { return std::generic_category().message(err); }

// Runs a reader of `path`: running out of memory there is the input's doing (a file too
// large for this machine, or a corrupt one that got past the checks), so it becomes
// Error(InvalidInput) naming the file instead of a bare std::bad_alloc.
template <class F>
decltype(auto) out_of_memory_is_input(const std::string& path, F&& read) {
  try {
    return read();
  } catch (const std::bad_alloc&) {
    fail(ErrorCode::InvalidInput, path, "out of memory while reading it (it needs more memory than is available)");
  }
}

}  // namespace eg::io
