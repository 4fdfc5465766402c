// The case tables: the committed edge-group table is what the generator makes, keeps
// the classic polygons, and has the fewest group-2 triangles possible; the paper's
// Figure 4 cases; the polygons that cannot avoid group 2 (Section 6).
#include <gtest/gtest.h>

#include <string>

#include "engine/case_polygons.h"
#include "engine/case_table.h"
#include "engine/edge_groups.h"
#include "engine/table_generator.h"
#include "support/test_support.h"

namespace eg {
namespace {

int group2_triangles(const CaseTable& t, int c) {
  int n = 0;
  for (int i = 0; i < t.triangle_count[c]; ++i) n += t.groups[c][i] == 2;
  return n;
}

int case_of(std::initializer_list<int> corners) {
  int c = 0;
  for (int k : corners) c |= 1 << k;
  return c;
}

TEST(EdgeGroupTable, CommittedFileIsWhatTheGeneratorMakes) {
  const std::string committed = test::read_file(std::string(EG_SOURCE_DIR) + "/engine/tables/edgegroup_table.inc");
  EXPECT_EQ(committed, edgegroup_table_source()) << "run build/tools/gen_edgegroup_table engine/tables/edgegroup_table.inc";
}

TEST(EdgeGroupTable, KeepsTheClassicPolygonsAndWinding) {
  for (int c = 0; c < 256; ++c) {
    const auto a = case_polygons(classic_case_table(), c), b = case_polygons(edgegroup_case_table(), c);
    ASSERT_EQ(a.size(), b.size()) << "case " << c;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].size, b[i].size) << "case " << c;
      EXPECT_EQ(a[i].edges, b[i].edges) << "case " << c;  // same cycle, same direction, same start
    }
    EXPECT_EQ(classic_case_table().triangle_count[c], edgegroup_case_table().triangle_count[c]);
  }
}

TEST(EdgeGroupTable, HasTheFewestGroupTwoTrianglesOfAnyLegalTable) {
  int classic_total = 0, ours_total = 0;
  for (int c = 0; c < 256; ++c) {
    int minimum = 0;
    for (const CasePolygon& p : case_polygons(classic_case_table(), c)) minimum += min_group2(p);
    EXPECT_EQ(group2_triangles(edgegroup_case_table(), c), minimum) << "case " << c;
    EXPECT_LE(minimum, group2_triangles(classic_case_table(), c)) << "case " << c;
    classic_total += group2_triangles(classic_case_table(), c);
    ours_total += group2_triangles(edgegroup_case_table(), c);
    // No triangle of either table lies in a face (also checked cell by cell in test_marching_cubes).
    for (const CaseTable* t : {&classic_case_table(), &edgegroup_case_table()})
      for (int i = 0; i < t->triangle_count[c]; ++i)
        EXPECT_FALSE(is_face_triangle(t->triangles[c][3 * i], t->triangles[c][3 * i + 1], t->triangles[c][3 * i + 2]));
  }
  EXPECT_LT(ours_total, classic_total);
  EXPECT_EQ(ours_total, 56);  // the 28 hexagons below, two each
}

TEST(EdgeGroupTable, PaperFigure4CasesLoseGroupTwo) {
  // Lorensen & Cline's case 5 (three corners in an L on one face), the complement of
  // case 6 (an edge plus the opposite corner: five corners set, one heptagon) and case
  // 11 (a chain of four corners turning in x, y, z).
  const int case5 = case_of({0, 1, 2});
  const int case6_complement = 255 - case_of({0, 1, 6});
  const int case11 = case_of({0, 1, 2, 6});
  for (int c : {case5, case6_complement, case11}) {
    SCOPED_TRACE("case index " + std::to_string(c));
    EXPECT_GT(group2_triangles(classic_case_table(), c), 0);
    EXPECT_EQ(group2_triangles(edgegroup_case_table(), c), 0);
  }
  EXPECT_EQ(case_polygons(classic_case_table(), case6_complement).front().size, 7);
}

TEST(EdgeGroupTable, TheHexagonsThatCannotAvoidGroupTwo) {
  // Section 6: some polygons keep group 2 in every legal triangulation. They are the 28
  // hexagons of the classic table around a corner and its three neighbours (L&C case 9)
  // or its complement-like configurations: each of their 14 triangulations (or 4 legal
  // ones when in-face diagonals are excluded) has at least two group-2 triangles.
  int hexagons = 0;
  for (int c = 0; c < 256; ++c)
    for (const CasePolygon& p : case_polygons(classic_case_table(), c)) {
      const int m = min_group2(p);
      if (m == 0) continue;
      ++hexagons;
      EXPECT_EQ(p.size, 6) << "case " << c;
      EXPECT_EQ(m, 2) << "case " << c;
      for (const Triangulation& t : polygon_triangulations(p.size)) {
        if (!is_legal(p, t)) continue;
        int g2 = 0;
        for (const LocalTriangle& tri : t) g2 += edge_group(p.edges[tri[0]], p.edges[tri[1]], p.edges[tri[2]]) == 2;
        EXPECT_GE(g2, 2) << "case " << c;
      }
    }
  EXPECT_EQ(hexagons, 28);
  EXPECT_GT(min_group2(case_polygons(classic_case_table(), case_of({0, 1, 3, 4})).front()), 0);  // the tripod
}

TEST(CasePolygons, TriangulationCountsAreCatalanNumbers) {
  EXPECT_EQ(polygon_triangulations(3).size(), 1u);
  EXPECT_EQ(polygon_triangulations(4).size(), 2u);
  EXPECT_EQ(polygon_triangulations(5).size(), 5u);
  EXPECT_EQ(polygon_triangulations(6).size(), 14u);
  EXPECT_EQ(polygon_triangulations(7).size(), 42u);
  for (int n = 3; n <= 7; ++n)
    for (const Triangulation& t : polygon_triangulations(n)) {
      EXPECT_EQ(int(t.size()), n - 2);
      for (const LocalTriangle& tri : t) EXPECT_TRUE(tri[0] < tri[1] && tri[1] < tri[2]);  // polygon winding
    }
}

TEST(CasePolygons, EveryClassicCaseIsMadeOfPolygons) {
  int polygons = 0;
  for (int c = 0; c < 256; ++c) polygons += int(case_polygons(classic_case_table(), c).size());
  EXPECT_GT(polygons, 256);
  EXPECT_EQ(case_polygons(classic_case_table(), 0).size(), 0u);
  EXPECT_EQ(case_polygons(classic_case_table(), case_of({0})).front().size, 3);
  EXPECT_EQ(case_polygons(classic_case_table(), case_of({0, 1, 2, 3})).front().size, 4);
}

}  // namespace
}  // namespace eg
