#include "engine/case_table.h"

#include <cstring>
#include <string>
#include <utility>

#include "edgegroups/edgegroups.h"

namespace eg {

namespace {
const char* const kClassicRows[256] = {
#include "engine/tables/classic_table.inc"
};

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'b') return 10 + (c - 'a');
  return -1;
}
}  // namespace

CaseTable parse_case_table(const char* const (&rows)[256], bool flip_winding) {
  CaseTable table;
  for (int c = 0; c < 256; ++c) {
    const std::size_t n = std::strlen(rows[c]);
    if (n % 3 != 0 || n > 3 * CaseTable::kMaxTriangles)
      throw Error(ErrorCode::Internal, "case table row " + std::to_string(c) + " is malformed");
    table.triangle_count[c] = static_cast<std::uint8_t>(n / 3);
    table.triangles[c].fill(-1);
    for (std::size_t i = 0; i < n; ++i) {
      const int e = hex_digit(rows[c][i]);
      if (e < 0) throw Error(ErrorCode::Internal, "case table row " + std::to_string(c) + " has a bad edge");
      table.triangles[c][i] = static_cast<std::int8_t>(e);
    }
    if (flip_winding)
      for (std::size_t t = 0; t < n / 3; ++t) std::swap(table.triangles[c][3 * t + 1], table.triangles[c][3 * t + 2]);
  }
  return table;
}

const CaseTable& classic_case_table() {
  // With bit = below, Bourke's winding already faces -grad f (tested per case).
  static const CaseTable table = parse_case_table(kClassicRows, /*flip_winding=*/false);
  return table;
}

}  // namespace eg
