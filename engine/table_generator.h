// The edge-group table of the paper's Section 4.1, computed: every polygon of the
// classic table keeps its oriented boundary and gets the legal triangulation with the
// fewest group-2 triangles, then the lowest expected number of bad triangles (the sum
// over its triangles of their group's fraction of q < 0.1, Table 1), then the first in
// polygon_triangulations order. tools/gen_edgegroup_table writes the result to
// engine/tables/edgegroup_table.inc; tests/test_case_tables.cpp regenerates and compares.
#pragma once

#include <array>
#include <string>

#include "engine/case_polygons.h"

namespace eg {

// Fraction of [0,1]^3 with q < 0.1 per edge group (Table 1 at the default sampling),
// rounded to 1e-4 so the ranking cannot hinge on the last bits of a sum.
const std::array<double, 8>& group_bad_fractions();

struct TriangulationScore {
  int index = -1;             // into polygon_triangulations(size)
  int group2 = 0;             // triangles of edge group 2
  double expected_bad = 0.0;  // sum of group_bad_fractions over the triangles
};

// The best legal triangulation of p by the rule above.
TriangulationScore best_fixed_triangulation(const CasePolygon& p);
// The fewest group-2 triangles any legal triangulation of p has.
int min_group2(const CasePolygon& p);

// The text of engine/tables/edgegroup_table.inc.
std::string edgegroup_table_source();

}  // namespace eg
