// Marching Cubes case tables: for each of the 256 cases, the triangles as triples of
// cube edges (engine/cube.h). The kernel takes a table as a parameter, so the classic
// table and any generated table run through the same code.
#pragma once

#include <array>
#include <cstdint>

namespace eg {

struct CaseTable {
  static constexpr int kMaxTriangles = 5;
  std::array<std::uint8_t, 256> triangle_count{};
  // triangles[c][3*i + k]: edge of corner k of triangle i of case c.
  std::array<std::array<std::int8_t, 3 * kMaxTriangles>, 256> triangles{};
};

// Bourke's table, as used by the paper's "original MC" (engine/tables/classic_table.inc).
// Its triangles are wound so that their normals point along -grad f (see edgegroups.h).
const CaseTable& classic_case_table();

// Builds a table from 256 strings of hexadecimal edge digits (the .inc format).
// Throws eg::Error(Internal) if a string is malformed.
CaseTable parse_case_table(const char* const (&rows)[256], bool flip_winding);

}  // namespace eg
