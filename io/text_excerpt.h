// File content quoted in a one-line error message: at most about 60 characters, every
// byte that is not printable ASCII (newlines, control bytes, UTF-8, binary garbage)
// written as \xNN, so a message is always one line of plain text.
#pragma once

#include <string>
#include <string_view>

namespace eg::io {

std::string excerpt(std::string_view s);

}  // namespace eg::io
