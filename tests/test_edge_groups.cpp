// Edge groups of the cube: the symmetry group, the orbits of edge triples, the mapping to
// the paper's numbering (checked against every clue the paper gives) and the quality
// bounds of Tables 1 and 4.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/cube.h"
#include "engine/cube_symmetry.h"
#include "engine/edge_groups.h"
#include "engine/group_bounds.h"
#include "engine/quality.h"
#include "support/test_support.h"

namespace {

using eg::EdgeTriple;
namespace cube = eg::cube;

// Coarser than the CLI default to keep the suite fast; the extrema are refined by local
// search, so they do not depend on it (the values below hold from 11^3 up to 201^3).
constexpr int kTestSamples = 41;

const std::vector<eg::GroupStats>& table1() {
  static const auto t = eg::cube_group_bounds(false, kTestSamples);
  return t;
}
const std::vector<eg::GroupStats>& table4() {
  static const auto t = eg::cube_group_bounds(true, kTestSamples);
  return t;
}

std::vector<EdgeTriple> all_triples() {
  std::vector<EdgeTriple> out;
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b)
      for (int c = b + 1; c < 12; ++c) out.push_back({a, b, c});
  return out;
}

int shared_corners(int a, int b, int c) { return eg::triple_shape(a, b, c).shared_corners; }

const eg::TripleOrbit& orbit_of_group(int group) {
  for (const auto& o : eg::edge_triple_orbits())
    if (o.group == group) return o;
  throw std::logic_error("no orbit");
}

// Radius ratio of the triangle on edges (a, b, c) at parameters t, computed here from
// cube.h alone (independent of group_bounds.cpp).
double plain_quality(const EdgeTriple& e, const std::array<double, 3>& t) {
  std::array<eg::Point3d, 3> p;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      const int a = cube::kCorner[cube::kEdgeCorners[e[i]][0]][k];
      const int b = cube::kCorner[cube::kEdgeCorners[e[i]][1]][k];
      p[i][k] = a + t[i] * (b - a);
    }
  return eg::radius_ratio(p[0], p[1], p[2]);
}

// ---- the symmetry group ----------------------------------------------------------------

TEST(CubeSymmetry, FortyEightDistinctPermutationsOfCornersAndEdges) {
  std::array<int, 8> corners{};
  std::array<int, 12> edges{};
  std::iota(corners.begin(), corners.end(), 0);
  std::iota(edges.begin(), edges.end(), 0);
  const auto& syms = cube::symmetries();
  EXPECT_EQ(syms[0].corner, corners);  // identity first
  EXPECT_EQ(syms[0].edge, edges);
  std::set<std::array<int, 8>> distinct;
  int rotations = 0;
  for (const auto& s : syms) {
    std::array<int, 8> c = s.corner;
    std::sort(c.begin(), c.end());
    EXPECT_EQ(c, corners);
    std::array<int, 12> e = s.edge;
    std::sort(e.begin(), e.end());
    EXPECT_EQ(e, edges);  // every edge goes to an edge: the corner map keeps adjacency
    for (int k = 0; k < 12; ++k)
      for (int axis = 0; axis < 3; ++axis)  // an axis permutation keeps parallel edges parallel
        if (s.axis[axis] == cube::kEdgeAxis[k]) {
          EXPECT_EQ(cube::kEdgeAxis[s.edge[k]], axis);
        }
    distinct.insert(s.corner);
    rotations += s.determinant == 1;
  }
  EXPECT_EQ(distinct.size(), 48u);
  EXPECT_EQ(rotations, 24);
}

TEST(CubeSymmetry, ClosedUnderCompositionAndInverse) {
  const auto& syms = cube::symmetries();
  std::map<std::array<int, 8>, int> index;
  for (int i = 0; i < 48; ++i) index[syms[i].corner] = i;
  for (const auto& a : syms)
    for (const auto& b : syms) {
      std::array<int, 8> ab{};
      for (int c = 0; c < 8; ++c) ab[c] = a.corner[b.corner[c]];
      const auto it = index.find(ab);
      ASSERT_NE(it, index.end());
      const auto& product = syms[it->second];
      EXPECT_EQ(product.determinant, a.determinant * b.determinant);
      for (int e = 0; e < 12; ++e) EXPECT_EQ(product.edge[e], a.edge[b.edge[e]]);
    }
  for (const auto& a : syms) {  // every element has an inverse in the set
    std::array<int, 8> inverse{};
    for (int c = 0; c < 8; ++c) inverse[a.corner[c]] = c;
    EXPECT_TRUE(index.count(inverse));
  }
}

// ---- orbits of edge triples ------------------------------------------------------------

TEST(EdgeTriples, NineOrbitsPartitionThe220Triples) {
  const auto& orbits = eg::edge_triple_orbits();
  ASSERT_EQ(orbits.size(), 9u);
  std::set<EdgeTriple> seen;
  std::size_t total = 0;
  for (const auto& o : orbits) {
    total += o.triples.size();
    for (const auto& t : o.triples) EXPECT_TRUE(seen.insert(t).second);
  }
  EXPECT_EQ(total, 220u);
  EXPECT_EQ(seen.size(), all_triples().size());

  // Each orbit is closed under all 48 symmetries.
  for (const auto& o : orbits) {
    const std::set<EdgeTriple> members(o.triples.begin(), o.triples.end());
    for (const auto& s : cube::symmetries())
      for (const auto& t : o.triples) {
        EdgeTriple image = {s.edge[t[0]], s.edge[t[1]], s.edge[t[2]]};
        std::sort(image.begin(), image.end());
        EXPECT_TRUE(members.count(image));
      }
  }
}

TEST(EdgeTriples, OrbitSizes) {
  // Groups 0..7 then the face triples (U). Hand check: 8 corners (group 0), 3 axes x 4
  // choices of 3 of the 4 parallel edges (group 4), 6 faces x 4 (U).
  const std::map<int, std::size_t> expected = {{0, 8},  {1, 48}, {2, 24}, {3, 48}, {4, 12},
                                               {5, 24}, {6, 24}, {7, 8},  {eg::kFaceTriple, 24}};
  std::map<int, std::size_t> got;
  for (const auto& o : eg::edge_triple_orbits()) got[o.group] = o.triples.size();
  EXPECT_EQ(got, expected);
  std::vector<int> order;
  for (const auto& o : eg::edge_triple_orbits()) order.push_back(o.group);
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, eg::kFaceTriple}));
}

TEST(EdgeTriples, FaceTriplesAreTheThreeEdgeSubsetsOfTheSixFaces) {
  std::set<EdgeTriple> from_faces;
  for (int f = 0; f < 6; ++f)
    for (const auto& t : all_triples())
      if (std::all_of(t.begin(), t.end(), [&](int e) { return (cube::face_edges(f) >> e) & 1u; }))
        from_faces.insert(t);
  EXPECT_EQ(from_faces.size(), 24u);
  const auto& u = orbit_of_group(eg::kFaceTriple).triples;
  EXPECT_EQ(std::set<EdgeTriple>(u.begin(), u.end()), from_faces);
}

// The structural definition (TripleShape: shared corners, directions, pairs on a common
// face) is constant on each orbit and different between orbits, so it names the orbits.
TEST(EdgeTriples, ShapeIsConstantOnOrbitsAndDistinctAcrossThem) {
  std::vector<eg::TripleShape> shapes;
  for (const auto& o : eg::edge_triple_orbits()) {
    const auto first = eg::triple_shape(o.triples[0][0], o.triples[0][1], o.triples[0][2]);
    for (const auto& t : o.triples) {
      EXPECT_TRUE(eg::triple_shape(t[0], t[1], t[2]) == first);
      EXPECT_TRUE(eg::triple_shape(t[2], t[0], t[1]) == first);
    }
    for (const auto& s : shapes) EXPECT_FALSE(s == first);
    shapes.push_back(first);
    EXPECT_EQ(eg::group_of_shape(first), o.group);
  }
}

// The words of docs/paper_notes.md §2, checked on every member of each orbit.
TEST(EdgeTriples, GroupsMatchTheirDescriptions) {
  const auto corners_of = [](int e) {
    return std::set<int>{cube::kEdgeCorners[e][0], cube::kEdgeCorners[e][1]};
  };
  const auto touch = [&](int a, int b) {
    for (int c : corners_of(a))
      if (corners_of(b).count(c)) return true;
    return false;
  };
  const auto axis = [](int e) { return cube::kEdgeAxis[e]; };
  const auto common_face = [](int a, int b) {
    for (int f = 0; f < 6; ++f)
      if (((cube::face_edges(f) >> a) & 1u) && ((cube::face_edges(f) >> b) & 1u)) return true;
    return false;
  };
  for (const auto& o : eg::edge_triple_orbits()) {
    for (auto t : o.triples) {
      const int a = t[0], b = t[1], c = t[2];
      const std::set<int> axes = {axis(a), axis(b), axis(c)};
      const int touching = touch(a, b) + touch(b, c) + touch(a, c);
      // For an L + one edge: order so that (t[0], t[1]) is the L and t[2] the extra edge.
      if (touching == 1) {
        while (!touch(t[0], t[1])) std::rotate(t.begin(), t.begin() + 1, t.end());
      }
      const bool parallel_to_leg = axis(t[2]) == axis(t[0]) || axis(t[2]) == axis(t[1]);
      const int leg = axis(t[2]) == axis(t[0]) ? t[0] : t[1];
      switch (o.group) {
        case 0: {  // three edges meeting at one corner
          std::set<int> common = corners_of(a);
          for (int e : {b, c})
            for (auto it = common.begin(); it != common.end();)
              it = corners_of(e).count(*it) ? std::next(it) : common.erase(it);
          EXPECT_EQ(common.size(), 1u);
          break;
        }
        case 1:  // an L plus an edge parallel to one leg, opposite it on a common face
          EXPECT_EQ(touching, 1);
          EXPECT_TRUE(parallel_to_leg);
          EXPECT_TRUE(common_face(leg, t[2]));
          break;
        case 2:  // a non-planar zigzag path, one edge per direction
          EXPECT_EQ(touching, 2);
          EXPECT_EQ(axes.size(), 3u);
          break;
        case 3:  // an L plus an edge parallel to one leg, diagonally opposite it
          EXPECT_EQ(touching, 1);
          EXPECT_TRUE(parallel_to_leg);
          EXPECT_FALSE(common_face(leg, t[2]));
          break;
        case 4:  // three parallel edges
          EXPECT_EQ(axes.size(), 1u);
          break;
        case 5: {  // two parallel edges of one face + a perpendicular edge of the opposite face
          EXPECT_EQ(touching, 0);
          EXPECT_EQ(axes.size(), 2u);
          const int lone = axis(a) == axis(b) ? c : axis(a) == axis(c) ? b : a;
          for (int e : {a, b, c})
            if (e != lone) {
              EXPECT_FALSE(common_face(e, lone));
            }
          break;
        }
        case 6:  // an L plus a disjoint edge in the third direction
          EXPECT_EQ(touching, 1);
          EXPECT_EQ(axes.size(), 3u);
          break;
        case 7:  // three pairwise skew, mutually perpendicular edges
          EXPECT_EQ(touching, 0);
          EXPECT_EQ(axes.size(), 3u);
          EXPECT_FALSE(common_face(a, b) || common_face(b, c) || common_face(a, c));
          break;
        default:  // U: three edges of one face
          EXPECT_EQ(touching, 2);
          EXPECT_EQ(axes.size(), 2u);
      }
    }
  }
}

TEST(EdgeGroup, LookupAgreesWithOrbitsInEveryOrder) {
  for (const auto& o : eg::edge_triple_orbits())
    for (auto t : o.triples) {
      do {
        EXPECT_EQ(eg::edge_group(t[0], t[1], t[2]), o.group);
      } while (std::next_permutation(t.begin(), t.end()));
    }
  EXPECT_EQ(eg::edge_group(0, 1, 2), eg::kFaceTriple);  // bottom face
  EXPECT_EQ(eg::edge_group(0, 3, 8), 0);                // the three edges at corner 0
}

TEST(EdgeGroup, RejectsInvalidTriples) {
  for (auto bad : std::vector<EdgeTriple>{{0, 0, 1}, {1, 2, 1}, {-1, 2, 3}, {0, 1, 12}}) {
    try {
      eg::edge_group(bad[0], bad[1], bad[2]);
      ADD_FAILURE() << "no throw";
    } catch (const eg::Error& e) {
      EXPECT_EQ(e.code(), eg::ErrorCode::InvalidArgument);
    }
  }
  EXPECT_THROW(eg::group_representative(8), eg::Error);
  EXPECT_THROW(eg::group_triangle_quality(-1, {0.5, 0.5, 0.5}, false), eg::Error);
}

// ---- the paper's clues -----------------------------------------------------------------

// Lemma 1 splits the groups by the number of shared vertices: 0 -> {4, 5, 7},
// 1 -> {1, 3, 6}, 2 -> {0, 2} (plus the U, which the proof discards as planar).
TEST(PaperClues, Lemma1SplitBySharedVertices) {
  std::map<int, std::set<int>> groups_by_shared;
  for (const auto& o : eg::edge_triple_orbits()) {
    const auto& t = o.triples.front();
    groups_by_shared[shared_corners(t[0], t[1], t[2])].insert(o.group);
  }
  EXPECT_EQ(groups_by_shared[0], (std::set<int>{4, 5, 7}));
  EXPECT_EQ(groups_by_shared[1], (std::set<int>{1, 3, 6}));
  EXPECT_EQ(groups_by_shared[2], (std::set<int>{eg::kFaceTriple, 0, 2}));
}

// Lemma 1's counts. Reading: the proof sorts e0 < e1 < e2 and fixes e0 = 0, the lowest
// edge, so "configurations (0, e1, e2)" are the triples that contain edge 0; cases 1 and 2
// also fix e1 = 1, an edge that shares a corner with edge 0 (true in our numbering too),
// and count the third edges. The paper's Figure 9 numbering differs from ours by a cube
// symmetry, so we check the counts for every choice of the fixed edge / adjacent pair,
// and in particular for (0) and (0, 1) of our numbering.
TEST(PaperClues, Lemma1Counts) {
  for (int e0 = 0; e0 < 12; ++e0) {  // case 0: no shared vertex -> 11 configurations
    std::multiset<int> groups;
    for (int a = 0; a < 12; ++a)
      for (int b = a + 1; b < 12; ++b)
        if (a != e0 && b != e0 && shared_corners(e0, a, b) == 0) groups.insert(eg::edge_group(e0, a, b));
    EXPECT_EQ(groups.size(), 11u) << "edge " << e0;
    EXPECT_EQ(std::set<int>(groups.begin(), groups.end()), (std::set<int>{4, 5, 7}));
  }
  int adjacent_pairs = 0;
  for (int e0 = 0; e0 < 12; ++e0)
    for (int e1 = e0 + 1; e1 < 12; ++e1) {
      const std::set<int> c0 = {cube::kEdgeCorners[e0][0], cube::kEdgeCorners[e0][1]};
      if (!c0.count(cube::kEdgeCorners[e1][0]) && !c0.count(cube::kEdgeCorners[e1][1])) continue;
      ++adjacent_pairs;
      std::multiset<int> one, two;
      int planar = 0;
      for (int e2 = 0; e2 < 12; ++e2) {
        if (e2 == e0 || e2 == e1) continue;
        const int shared = shared_corners(e0, e1, e2);
        const int g = eg::edge_group(e0, e1, e2);
        if (shared == 1) one.insert(g);
        if (shared == 2 && g == eg::kFaceTriple) ++planar;
        if (shared == 2 && g != eg::kFaceTriple) two.insert(g);
      }
      // case 1: five configurations, groups 1, 3, 6 (1 and 3 twice: one per leg)
      EXPECT_EQ(one, (std::multiset<int>{1, 1, 3, 3, 6})) << e0 << "," << e1;
      // case 2: five edges touch the L, two of them are planar (a U): three remain, 0 and 2
      EXPECT_EQ(planar, 2);
      EXPECT_EQ(two, (std::multiset<int>{0, 2, 2})) << e0 << "," << e1;
    }
  EXPECT_EQ(adjacent_pairs, 24);  // 8 corners x 3 pairs of edges

  // The proof's own enumeration, in our numbering (edges 0 and 1 meet at corner 1).
  std::vector<int> case1, case2, discarded;
  for (int e2 = 2; e2 < 12; ++e2) {
    const int shared = shared_corners(0, 1, e2);
    if (shared == 1) case1.push_back(e2);
    if (shared == 2) (eg::edge_group(0, 1, e2) == eg::kFaceTriple ? discarded : case2).push_back(e2);
  }
  EXPECT_EQ(case1, (std::vector<int>{4, 5, 6, 7, 11}));  // groups 1, 1, 3, 3, 6
  EXPECT_EQ(case2, (std::vector<int>{8, 9, 10}));        // groups 2, 0, 2
  EXPECT_EQ(discarded, (std::vector<int>{2, 3}));        // planar: the paper's 3 and 5
}

// "Edge groups 5 and 6 ... do not occur in the original MC table, since they only appear
// as components of the complement of case 6": in Bourke's table that complement is the
// heptagon (5 corners set, 7 active edges, 5 triangles); 5 and 6 occur nowhere else.
TEST(PaperClues, Groups5And6OnlyInTheComplementOfCase6) {
  const eg::CaseTable& table = eg::classic_case_table();
  std::map<int, int> count;
  int heptagon_cases = 0;
  for (int c = 0; c < 256; ++c) {
    const int active = __builtin_popcount(cube::active_edges(c));
    const bool heptagon = __builtin_popcount(c) == 5 && active == 7 && table.triangle_count[c] == 5;
    heptagon_cases += heptagon;
    for (int i = 0; i < table.triangle_count[c]; ++i) {
      const auto* t = &table.triangles[c][3 * i];
      const int g = eg::edge_group(t[0], t[1], t[2]);
      ++count[g];
      if (g == 5 || g == 6) {
        EXPECT_TRUE(heptagon) << "case " << c;
      }
    }
  }
  EXPECT_EQ(heptagon_cases, 24);
  EXPECT_EQ(count.count(eg::kFaceTriple), 0u);
  for (int g = 0; g < 8; ++g) EXPECT_GT(count[g], 0) << "group " << g;
}

// ---- Table 1 -----------------------------------------------------------------------------

TEST(Table1, ExtremaAndTheirClosedForms) {
  const auto& t = table1();
  ASSERT_EQ(t.size(), 8u);
  const double common_min = 4.0 * (std::sqrt(15.0) - 3.0) / 5.0;  // sides sqrt5/2, sqrt5/2, sqrt3
  for (int g : {4, 5, 7}) {  // non-degenerate, with the same lower bound
    EXPECT_GT(t[g].min, 0.5) << g;
    EXPECT_NEAR(t[g].min, t[4].min, 1e-3) << g;
    EXPECT_NEAR(t[g].min, common_min, 1e-6) << g;
  }
  for (int g : {0, 1, 2, 3, 6}) EXPECT_LT(t[g].min, 1e-6) << g;  // degenerate triangles occur
  // Group 2 cannot be equilateral: its best is a right isosceles triangle.
  EXPECT_LT(t[2].max, 0.9);
  EXPECT_NEAR(t[2].max, 2.0 * (std::sqrt(2.0) - 1.0), 1e-6);
  for (int g : {0, 1, 3, 4, 5, 6, 7}) EXPECT_NEAR(t[g].max, 1.0, 1e-6) << g;
}

// Group 2 is the one with a thick region of bad triangles ("non-zero density of
// degenerate triangles"): its cut points can be collinear and distinct (along a cube
// edge), where q falls quadratically with the distance, not linearly as at a corner.
TEST(Table1, Group2HasTheLargestBadRegion) {
  const auto& t = table1();
  EXPECT_GT(t[2].below_0_05, 0.01);
  for (int g = 0; g < 8; ++g) {
    if (g == 2) continue;
    EXPECT_GT(t[2].below_0_05, 5 * t[g].below_0_05) << g;
    EXPECT_GT(t[2].below_0_1, 5 * t[g].below_0_1) << g;
  }
  for (int g : {4, 5, 7}) EXPECT_EQ(t[g].below_0_2, 0.0) << g;
}

// How fast the bad region shrinks: fraction(q < eps) falls linearly with eps for group 2
// (collinear distinct cut points: q ~ height^2, a fat tube) but quadratically for the other
// degenerate groups (coincident cut points: q ~ distance, a thin tube).
TEST(Table1, Group2BadRegionShrinksOnlyLinearly) {
  constexpr int n = 80;
  for (int g : {0, 1, 2, 3, 6}) {
    long below_0_05 = 0, below_0_01 = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const double q = eg::group_triangle_quality(g, {(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n}, false);
          below_0_05 += q < 0.05;
          below_0_01 += q < 0.01;
        }
    ASSERT_GT(below_0_05, 0) << g;
    const double ratio = double(below_0_01) / double(below_0_05);  // 1/5 if linear, 1/25 if quadratic
    if (g == 2) {
      EXPECT_GT(ratio, 0.12);
    } else {
      EXPECT_LT(ratio, 0.08) << g;
    }
  }
}

// ---- Table 4 -----------------------------------------------------------------------------

TEST(Table4, MatchesThePaperWithin0002) {
  const double paper[8][2] = {{0.828, 1.0},   {0.395, 0.865}, {0.272, 0.598}, {0.417, 0.791},
                              {0.464, 0.93},  {0.788, 0.989}, {0.756, 0.881}, {0.978, 1.0}};
  const auto& t = table4();
  ASSERT_EQ(t.size(), 8u);
  for (int g = 0; g < 8; ++g) {
    EXPECT_NEAR(t[g].min, paper[g][0], 0.002) << "group " << g;
    EXPECT_NEAR(t[g].max, paper[g][1], 0.002) << "group " << g;
  }
  // Table 4 alone pins the numbering: each paper column matches exactly one orbit.
  for (int column = 0; column < 8; ++column) {
    int matches = 0;
    for (int g = 0; g < 8; ++g)
      matches += std::abs(t[g].min - paper[column][0]) <= 0.002 && std::abs(t[g].max - paper[column][1]) <= 0.002;
    EXPECT_EQ(matches, 1) << "column " << column;
  }
  EXPECT_NEAR(t[0].min, 2.0 * (std::sqrt(2.0) - 1.0), 1e-6);  // right isosceles
  EXPECT_NEAR(t[4].min, 2.0 * std::sqrt(3.0) - 3.0, 1e-6);    // isosceles, 120 degrees
}

// ---- statistics are sound ------------------------------------------------------------------

TEST(GroupBounds, ExtremaBoundEveryClosedGridSample) {
  constexpr int n = 25;  // includes the faces of [0, 1]^3, which the stats grid avoids
  for (bool transformed : {false, true}) {
    const auto& t = transformed ? table4() : table1();
    for (int g = 0; g < 8; ++g)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) {
            const double q = eg::group_triangle_quality(g, {i / (n - 1.0), j / (n - 1.0), k / (n - 1.0)}, transformed);
            if (std::isnan(q)) continue;  // collinear cut points: no plane
            ASSERT_GE(q, t[g].min - 1e-9) << g;
            ASSERT_LE(q, t[g].max + 1e-9) << g;
          }
  }
}

TEST(GroupBounds, FractionsHistogramAndMeanAreConsistent) {
  for (bool transformed : {false, true})
    for (const auto& s : transformed ? table4() : table1()) {
      EXPECT_NEAR(std::accumulate(s.histogram.begin(), s.histogram.end(), 0.0), 1.0, 1e-12);
      EXPECT_LE(s.below_0_05, s.below_0_1);
      EXPECT_LE(s.below_0_1, s.below_0_2);
      // q < 0.2 is exactly the first four bins
      EXPECT_NEAR(s.below_0_2, s.histogram[0] + s.histogram[1] + s.histogram[2] + s.histogram[3], 1e-12);
      EXPECT_GE(s.mean, s.min);
      EXPECT_LE(s.mean, s.max);
    }
  for (const auto& s : table4()) EXPECT_EQ(s.below_0_2, 0.0);  // no bad triangles after Macet
}

// A symmetry only permutes and reverses the t_i, so every member of an orbit has the same
// quality distribution; the sorted qualities on a grid symmetric under t -> 1 - t agree.
TEST(GroupBounds, QualityDistributionIsTheSameOnEveryOrbitMember) {
  constexpr int n = 6;
  const auto sorted_qualities = [&](const EdgeTriple& e) {
    std::vector<double> q;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) q.push_back(plain_quality(e, {(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n}));
    std::sort(q.begin(), q.end());
    return q;
  };
  for (const auto& o : eg::edge_triple_orbits()) {
    if (o.group == eg::kFaceTriple) continue;
    const auto reference = sorted_qualities(o.triples.front());
    for (const auto& t : o.triples) {
      const auto q = sorted_qualities(t);
      for (std::size_t i = 0; i < q.size(); ++i) ASSERT_NEAR(q[i], reference[i], 1e-12) << o.group;
    }
  }
}

TEST(GroupBounds, DeterministicAndValidated) {
  const auto a = eg::cube_group_bounds(true, 17), b = eg::cube_group_bounds(true, 17);
  for (int g = 0; g < 8; ++g) {
    EXPECT_EQ(a[g].mean, b[g].mean);
    EXPECT_EQ(a[g].histogram, b[g].histogram);
  }
  for (int bad : {0, 1, 1001}) {
    try {
      eg::cube_group_bounds(false, bad);
      ADD_FAILURE() << "no throw for " << bad;
    } catch (const eg::Error& e) {
      EXPECT_EQ(e.code(), eg::ErrorCode::InvalidArgument);
    }
  }
}

// ---- the CLI -------------------------------------------------------------------------------

TEST(GroupsCommand, JsonHasBothTablesWithTheDocumentedKeys) {
  const auto r = eg::test::run_cli("groups --json --samples 11");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 2u);
  for (const char* table : {"cube", "cube_transformed"}) {
    ASSERT_TRUE(j.contains(table));
    ASSERT_EQ(j[table].size(), 8u);
    for (int g = 0; g < 8; ++g) {
      const auto& row = j[table][g];
      EXPECT_EQ(row.size(), 8u);
      EXPECT_EQ(row["group"].get<int>(), g);
      for (const char* key : {"min", "max", "mean", "below_0_05", "below_0_1", "below_0_2"})
        EXPECT_TRUE(row[key].is_number()) << key;
      ASSERT_EQ(row["histogram"].size(), 20u);
      double sum = 0;
      for (const auto& x : row["histogram"]) sum += x.get<double>();
      EXPECT_NEAR(sum, 1.0, 1e-9);
    }
  }
  EXPECT_NEAR(j["cube_transformed"][2]["min"].get<double>(), 0.272, 0.002);
}

TEST(GroupsCommand, TextHasOneRowPerGroupInEachTable) {
  const auto r = eg::test::run_cli("groups --samples 11");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cube_transformed"), std::string::npos);
  int rows = 0;
  for (std::size_t at = 0; (at = r.out.find('|', at)) != std::string::npos; at = r.out.find('\n', at)) ++rows;
  EXPECT_EQ(rows, 16);
}

// --cell bcc and kuhn are tested in test_tet_groups.cpp.
TEST(GroupsCommand, UnknownCellsAndBadSamplesAreUsageErrors) {
  EXPECT_EQ(eg::test::run_cli("groups --cell sphere").exit_code, 2);
  EXPECT_EQ(eg::test::run_cli("groups --samples 1").exit_code, 2);
}

}  // namespace
