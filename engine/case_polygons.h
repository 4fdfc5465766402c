// The polygons inside the Marching Cubes cases and their triangulations (paper Section
// 4.1). A case table's triangles in one cell form polygons without interior vertices;
// any table that keeps those polygons (same oriented boundary cycles) has the same
// topology and joins its neighbours crack-free, whatever triangulation it picks.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "engine/case_table.h"

namespace eg {

inline constexpr int kMaxPolygonSize = 7;  // the heptagon of the complement of case 6

struct CasePolygon {
  int size = 0;
  std::array<int, kMaxPolygonSize> edges{};  // cube edges in boundary order (the table's winding)
};

// The polygons of case c of a table, from the boundary of its triangles: directed sides
// used once, chained into cycles. Each cycle starts at its smallest edge; cycles are
// ordered by that edge. Throws Error(Internal) if the triangles do not form polygons.
std::vector<CasePolygon> case_polygons(const CaseTable& table, int c);

using LocalTriangle = std::array<std::uint8_t, 3>;  // polygon corner indices, polygon winding
using Triangulation = std::vector<LocalTriangle>;

// All triangulations of a convex n-gon (3 <= n <= 7; Catalan(n-2) of them) in a fixed
// order: triangle (0, k, n-1) for k = 1..n-2, recursively.
const std::vector<Triangulation>& polygon_triangulations(int n);

// The triangulations of an n-gon (3 <= n <= 7) as indices into its distinct triangles,
// so that a triangle shared by several triangulations is rated once
// (engine/dynamic_triangulation.h).
struct TriangulationIndex {
  std::vector<LocalTriangle> triangles;           // distinct, in order of first use
  std::vector<std::array<std::uint8_t, 5>> uses;  // per triangulation of polygon_triangulations(n)
  // Per triangulation, its triangles' corners one after the other (3 (n - 2) of them): the
  // kernel writes a chosen triangulation's triangles with one flat loop.
  std::vector<std::array<std::uint8_t, 15>> corners;
};
const TriangulationIndex& triangulation_index(int n);

// True when the three cube edges lie on one face: such a triangle is flat in the face.
bool is_face_triangle(int e0, int e1, int e2);

// True when two distinct cube edges lie on a common face.
bool share_a_face(int e0, int e1);

// A triangulation is legal when none of its diagonals (sides that are not polygon
// sides) joins two vertices on a common cube face. Such a diagonal lies in that face,
// where the neighbouring cell may use it too: the edge would then have four triangles.
// This also rules out the flat triangles on three edges of one face.
bool is_legal(const CasePolygon& p, const Triangulation& t);

}  // namespace eg
