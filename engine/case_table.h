// Marching Cubes case tables: for each of the 256 cases, the triangles as triples of
// cube edges (engine/cube.h). The kernel takes a table as a parameter, so the classic,
// edge-group and dynamic tables all run through the same code.
#pragma once

#include <array>
#include <cstdint>

#include "edgegroups/edgegroups.h"

namespace eg {

struct CaseTable {
  static constexpr int kMaxTriangles = 5;
  static constexpr int kMaxPolygons = 4;
  static constexpr int kMaxPolygonSize = 7;

  std::array<std::uint8_t, 256> triangle_count{};
  // triangles[c][3*i + k]: edge of corner k of triangle i of case c.
  std::array<std::array<std::int8_t, 3 * kMaxTriangles>, 256> triangles{};
  // Edge group (0..7, the paper's numbering) of each triangle.
  std::array<std::array<std::int8_t, kMaxTriangles>, 256> groups{};

  // The polygons the triangles make up (engine/case_polygons.h), with a bit mask of
  // their legal triangulations (bit i: polygon_triangulations(size)[i] has no triangle
  // lying in a cube face).
  struct Polygon {
    std::uint8_t size = 0;
    std::array<std::int8_t, kMaxPolygonSize> edges{};
    std::uint64_t legal = 0;
  };
  std::array<std::uint8_t, 256> polygon_count{};
  std::array<std::array<Polygon, kMaxPolygons>, 256> polygons{};

  // When set, the kernel re-triangulates every polygon of four or more corners in every
  // cell, picking the legal triangulation with the best worst radius ratio for the
  // actual vertex positions (ties: the first in polygon_triangulations order).
  bool dynamic = false;
};

// Bourke's table, as used by the paper's "original MC" (engine/tables/classic_table.inc).
// Its triangles are wound so that their normals point along -grad f (see edgegroups.h).
const CaseTable& classic_case_table();
// The paper's Section 4.1 table: the classic polygons, each triangulated with the fewest
// group-2 triangles (engine/tables/edgegroup_table.inc, made by tools/gen_edgegroup_table).
const CaseTable& edgegroup_case_table();
// The classic polygons, triangulated per cell (CaseTable::dynamic).
const CaseTable& dynamic_case_table();
const CaseTable& case_table(Table kind);

// Builds a table from 256 strings of hexadecimal edge digits (the .inc format) and
// derives its groups and polygons. Throws eg::Error(Internal) if a row is malformed.
CaseTable parse_case_table(const char* const (&rows)[256]);

}  // namespace eg
