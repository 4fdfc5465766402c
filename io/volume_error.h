// How the volume readers report bad input: one line, "PATH: problem", in an eg::Error.
#pragma once

#include <string>
#include <system_error>

#include "edgegroups/edgegroups.h"

namespace eg::io {

[[noreturn]] inline void fail(ErrorCode code, const std::string& path, const std::string& problem) {
  throw Error(code, path + ": " + problem);
}

// "No such file or directory" for ENOENT, ...
inline std::string errno_text(int err) { return std::generic_category().message(err); }

}  // namespace eg::io
