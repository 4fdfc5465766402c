// Sizes on the command line: "512M", "2G", "4096K", "100000" (bytes); K, M, G, T are
// powers of 1024, with an optional trailing "B" or "iB".
#pragma once

#include <cctype>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>

#include "edgegroups/edgegroups.h"

namespace eg::cli {

inline std::optional<std::size_t> byte_size(const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (...) {
    return std::nullopt;
  }
  std::string unit = text.substr(used);
  for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
  if (unit.size() > 1 && unit.back() == 'B') unit.pop_back();
  if (unit.size() > 1 && unit.back() == 'I') unit.pop_back();
  double scale = 1;
  if (unit == "K") scale = 1024.0;
  else if (unit == "M") scale = 1024.0 * 1024.0;
  else if (unit == "G") scale = 1024.0 * 1024.0 * 1024.0;
  else if (unit == "T") scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
  else if (!unit.empty() && unit != "B") return std::nullopt;
  const double bytes = value * scale;
  if (!(bytes >= 1) || !std::isfinite(bytes) || bytes > 1e18) return std::nullopt;
  return std::size_t(bytes);
}

inline bool valid_byte_size(const std::string& text) { return byte_size(text).has_value(); }

inline std::size_t parse_byte_size(const std::string& text) {
  const auto bytes = byte_size(text);
  if (!bytes) throw Error(ErrorCode::InvalidArgument, "invalid size '" + text + "' (use e.g. 512M or 2G)");
  return *bytes;
}

}  // namespace eg::cli
