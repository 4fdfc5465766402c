// Edge groups of the BCC and Kuhn tetrahedra (the paper's Section 6 and Table 5): the
// cells, their isometry groups, the Marching Tetrahedra triples, the orbits (and why the
// paper's counts 4 and 9 differ from ours for Kuhn), and the quality bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"
#include "engine/group_bounds.h"
#include "engine/quality.h"
#include "engine/tet_groups.h"
#include "support/test_support.h"

namespace {

using eg::EdgeTriple;
using eg::Cell;
using eg::tet::TripleKind;
namespace tet = eg::tet;

constexpr int kTestSamples = 41;  // as in test_edge_groups.cpp: extrema are refined anyway

const std::vector<eg::GroupStats>& bounds(Cell cell) {
  static const auto bcc = tet::tet_groups_bounds(Cell::Bcc, kTestSamples);
  static const auto kuhn = tet::tet_groups_bounds(Cell::Kuhn, kTestSamples);
  return cell == Cell::Bcc ? bcc : kuhn;
}

double volume(const tet::Tetrahedron& t) {
  std::array<std::array<double, 3>, 3> m;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) m[i][k] = t[i + 1][k] - t[0][k];
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                     m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  return std::abs(det) / 6.0;
}

int group_of(Cell cell, const EdgeTriple& t) {
  const auto& groups = tet::edge_groups(cell);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const auto& u : groups[g].triples)
      if (u == t) return static_cast<int>(g);
  return -1;
}

EdgeTriple path_triple(int a, int b, int c, int d) {
  EdgeTriple t = {tet::edge_between(a, b), tet::edge_between(b, c), tet::edge_between(c, d)};
  std::sort(t.begin(), t.end());
  return t;
}

// Squared length times 4, an integer for both cells (BCC: 4, 3; Kuhn: 4, 8, 12).
int length_code(Cell cell, int a, int b) {
  const auto& v = tet::tetrahedron(cell);
  double d = 0;
  for (int k = 0; k < 3; ++k) d += (v[a][k] - v[b][k]) * (v[a][k] - v[b][k]);
  return static_cast<int>(std::lround(4 * d));
}

// ---- the cells -------------------------------------------------------------------------

TEST(TetCells, BccEdgeLengthsAndLattice) {
  const auto& t = tet::tetrahedron(Cell::Bcc);
  const auto l = tet::edge_lengths(t);
  for (int e = 0; e < 6; ++e) {
    const auto& ev = tet::kEdgeVertices[e];
    const bool opposite_long = (ev[0] == 0 && ev[1] == 1) || (ev[0] == 2 && ev[1] == 3);
    EXPECT_NEAR(l[e], opposite_long ? 1.0 : std::sqrt(3.0) / 2.0, 1e-15) << "edge " << e;
  }
  // Edges 0-1 and 2-3 are opposite (disjoint) and perpendicular: along x and along y.
  EXPECT_NEAR(volume(t), 1.0 / 12.0, 1e-15);  // 12 Delaunay tetrahedra per cubic cell of 2 points
  for (const auto& v : t) {  // all points of Z^3 or all of Z^3 + (1/2, 1/2, 1/2)
    const bool integral = v[0] == std::floor(v[0]) && v[1] == std::floor(v[1]) && v[2] == std::floor(v[2]);
    const bool half = std::abs(std::fmod(std::abs(v[0]), 1.0) - 0.5) < 1e-15 &&
                      std::abs(std::fmod(std::abs(v[1]), 1.0) - 0.5) < 1e-15 &&
                      std::abs(std::fmod(std::abs(v[2]), 1.0) - 0.5) < 1e-15;
    EXPECT_TRUE(integral || half);
  }
}

TEST(TetCells, KuhnEdgeLengths) {
  const auto l = tet::edge_lengths(tet::tetrahedron(Cell::Kuhn));
  // edges 01 02 03 12 13 23: the path 0-1-2-3 of unit edges, two face diagonals, the body diagonal
  const std::array<double, 6> expected = {1, std::sqrt(2.0), std::sqrt(3.0), 1, std::sqrt(2.0), 1};
  for (int e = 0; e < 6; ++e) EXPECT_NEAR(l[e], expected[e], 1e-15) << "edge " << e;
  EXPECT_NEAR(volume(tet::tetrahedron(Cell::Kuhn)), 1.0 / 6.0, 1e-15);  // 6 per unit cube
}

TEST(TetCells, EdgeNumbering) {
  for (int e = 0; e < 6; ++e) {
    EXPECT_LT(tet::kEdgeVertices[e][0], tet::kEdgeVertices[e][1]);
    EXPECT_EQ(tet::edge_between(tet::kEdgeVertices[e][0], tet::kEdgeVertices[e][1]), e);
    EXPECT_EQ(tet::edge_between(tet::kEdgeVertices[e][1], tet::kEdgeVertices[e][0]), e);
  }
  EXPECT_EQ(tet::edge_between(2, 2), -1);
  EXPECT_EQ(tet::edge_between(0, 4), -1);
}

// ---- isometry groups -------------------------------------------------------------------

std::array<int, 4> compose(const std::array<int, 4>& a, const std::array<int, 4>& b) {
  std::array<int, 4> ab{};
  for (int i = 0; i < 4; ++i) ab[i] = a[b[i]];
  return ab;
}

void expect_group(const std::vector<tet::Symmetry>& g) {
  ASSERT_FALSE(g.empty());
  EXPECT_EQ(g[0].vertex, (std::array<int, 4>{0, 1, 2, 3}));
  std::set<std::array<int, 4>> members;
  for (const auto& s : g) members.insert(s.vertex);
  EXPECT_EQ(members.size(), g.size());
  for (const auto& a : g)
    for (const auto& b : g) EXPECT_TRUE(members.count(compose(a.vertex, b.vertex)));
  for (const auto& s : g) {  // the edge action agrees with the vertex action
    std::array<int, 6> sorted_edges = s.edge;
    std::sort(sorted_edges.begin(), sorted_edges.end());
    EXPECT_EQ(sorted_edges, (std::array<int, 6>{0, 1, 2, 3, 4, 5}));
    for (int e = 0; e < 6; ++e)
      EXPECT_EQ(s.edge[e], tet::edge_between(s.vertex[tet::kEdgeVertices[e][0]], s.vertex[tet::kEdgeVertices[e][1]]));
  }
}

TEST(TetIsometries, RegularAndGenericTetrahedraForScale) {
  // All 4! permutations for the regular tetrahedron, only the identity for a generic one.
  const tet::Tetrahedron regular = {{{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}}};
  const auto r = tet::isometries(regular);
  EXPECT_EQ(r.size(), 24u);
  expect_group(r);
  EXPECT_EQ(std::count_if(r.begin(), r.end(), [](const tet::Symmetry& s) { return s.determinant == 1; }), 12);
  EXPECT_EQ(tet::isometries({{{0, 0, 0}, {1, 0, 0}, {0.2, 1.1, 0}, {0.3, 0.4, 1.7}}}).size(), 1u);
  EXPECT_THROW(tet::isometries({{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}}), eg::Error);
}

// BCC: two lengths, and the two long edges 0-1, 2-3 are opposite. A distance-preserving
// permutation must map the pair {01, 23} to itself, and every such permutation preserves
// all distances (there are only the two lengths). That is the stabilizer of one of the 3
// perfect matchings of K4 in S4: 24 / 3 = 8, the dihedral group D4; in space it is D2d: the
// identity and three half-turns (4 rotations), two mirror planes and two 90-degree
// rotoreflections (4 reflections).
TEST(TetIsometries, BccHasOrder8) {
  const auto g = tet::isometries(tet::tetrahedron(Cell::Bcc));
  ASSERT_EQ(g.size(), 8u);
  expect_group(g);
  for (const auto& s : g) {
    const std::set<int> long_edges = {s.edge[tet::edge_between(0, 1)], s.edge[tet::edge_between(2, 3)]};
    EXPECT_EQ(long_edges, (std::set<int>{tet::edge_between(0, 1), tet::edge_between(2, 3)}));
  }
  EXPECT_EQ(std::count_if(g.begin(), g.end(), [](const tet::Symmetry& s) { return s.determinant == 1; }), 4);
  // Transitive on vertices (so all four stars are alike).
  std::set<int> images;
  for (const auto& s : g) images.insert(s.vertex[0]);
  EXPECT_EQ(images.size(), 4u);
}

// Kuhn: three lengths. The body diagonal 0-3 (sqrt 3) is the only longest edge, so {0, 3}
// is kept; the unit edges form the path 0-1-2-3, which must map to itself: the identity or
// the reversal (0 3)(1 2). The reversal keeps the face diagonals 0-2 and 1-3 (swapped), so
// the order is 2. It is x -> (1-z, 1-y, 1-x), a half-turn: the Kuhn tetrahedron is chiral.
TEST(TetIsometries, KuhnHasOrder2) {
  const auto g = tet::isometries(tet::tetrahedron(Cell::Kuhn));
  ASSERT_EQ(g.size(), 2u);
  expect_group(g);
  EXPECT_EQ(g[1].vertex, (std::array<int, 4>{3, 2, 1, 0}));
  EXPECT_EQ(g[1].determinant, 1);
}

// The symmetries of the lattice (Z^3 for Kuhn, BCC for BCC) that keep the tetrahedron are
// all of its isometries: the lattice adds nothing that acts on one cell.
TEST(TetIsometries, LatticeStabilizerIsTheWholeIsometryGroup) {
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const auto own = tet::isometries(tet::tetrahedron(cell));
    const auto lattice = tet::lattice_stabilizer(tet::tetrahedron(cell), tet::lattice_of(cell));
    ASSERT_EQ(lattice.size(), own.size()) << cell_name(cell);
    for (std::size_t i = 0; i < own.size(); ++i) {
      EXPECT_EQ(lattice[i].vertex, own[i].vertex);
      EXPECT_EQ(lattice[i].determinant, own[i].determinant);
    }
  }
  // The BCC cell is not a cell of Z^3: there the half-integral translations are missing.
  EXPECT_LT(tet::lattice_stabilizer(tet::tetrahedron(Cell::Bcc), tet::Lattice::Cubic).size(), 8u);
}

// ---- Marching Tetrahedra triples --------------------------------------------------------

TEST(MtTriples, FourStarsAndTwelveQuadTriples) {
  const auto& all = tet::mt_triples();
  ASSERT_EQ(all.size(), 16u);
  std::set<EdgeTriple> stars, quads;
  for (const auto& t : all) (t.kind == TripleKind::Star ? stars : quads).insert(t.edges);
  EXPECT_EQ(stars.size(), 4u);
  EXPECT_EQ(quads.size(), 12u);

  std::set<EdgeTriple> expected_stars, expected_quads, faces;
  for (int v = 0; v < 4; ++v) {
    EdgeTriple s{};
    int n = 0;
    for (int e = 0; e < 6; ++e)
      if (tet::kEdgeVertices[e][0] == v || tet::kEdgeVertices[e][1] == v) s[n++] = e;
    expected_stars.insert(s);
    std::array<int, 3> others{};
    n = 0;
    for (int u = 0; u < 4; ++u)
      if (u != v) others[n++] = u;
    EdgeTriple f = {tet::edge_between(others[0], others[1]), tet::edge_between(others[0], others[2]),
                    tet::edge_between(others[1], others[2])};
    std::sort(f.begin(), f.end());
    faces.insert(f);
  }
  // The three 2-2 splits; each quad has 4 edges and each choice of 3 is a triangle of one of
  // its two triangulations.
  for (const auto& split : std::vector<std::array<int, 4>>{{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}}) {
    std::vector<int> quad;
    for (int a : {split[0], split[1]})
      for (int c : {split[2], split[3]}) quad.push_back(tet::edge_between(a, c));
    for (int skip = 0; skip < 4; ++skip) {
      EdgeTriple t{};
      int n = 0;
      for (int i = 0; i < 4; ++i)
        if (i != skip) t[n++] = quad[i];
      std::sort(t.begin(), t.end());
      expected_quads.insert(t);
    }
  }
  EXPECT_EQ(stars, expected_stars);
  EXPECT_EQ(quads, expected_quads);
  // With the 4 face triples (never a triangle: flat in the face) they are all C(6,3) = 20.
  std::set<EdgeTriple> everything = stars;
  everything.insert(quads.begin(), quads.end());
  for (const auto& f : faces) EXPECT_FALSE(everything.count(f));
  everything.insert(faces.begin(), faces.end());
  EXPECT_EQ(everything.size(), 20u);
  // The quad triples are the 12 Hamiltonian paths of K4.
  for (const auto& t : quads) {
    const auto v = tet::triple_vertices(t, TripleKind::Quad);
    EXPECT_EQ(path_triple(v[0], v[1], v[2], v[3]), t);
    EXPECT_LT(v[0], v[3]);
  }
}

// ---- orbits ------------------------------------------------------------------------------

void expect_partition(Cell cell) {
  const auto& groups = tet::edge_groups(cell);
  const auto iso = tet::isometries(tet::tetrahedron(cell));
  std::set<EdgeTriple> seen;
  for (const auto& o : groups) {
    const std::set<EdgeTriple> members(o.triples.begin(), o.triples.end());
    EXPECT_TRUE(std::is_sorted(o.triples.begin(), o.triples.end()));
    for (const auto& t : o.triples) {
      EXPECT_TRUE(seen.insert(t).second);
      for (const auto& s : iso) {
        EdgeTriple image = {s.edge[t[0]], s.edge[t[1]], s.edge[t[2]]};
        std::sort(image.begin(), image.end());
        EXPECT_TRUE(members.count(image));
      }
    }
    // Orbit-stabilizer: |orbit| * |stabilizer of its first triple| = |group|.
    std::size_t stabilizer = 0;
    for (const auto& s : iso) {
      EdgeTriple image = {s.edge[o.triples[0][0]], s.edge[o.triples[0][1]], s.edge[o.triples[0][2]]};
      std::sort(image.begin(), image.end());
      stabilizer += image == o.triples[0];
    }
    EXPECT_EQ(o.triples.size() * stabilizer, iso.size());
  }
  EXPECT_EQ(seen.size(), 16u);
}

// BCC: 4 groups of 4 triples, matching the paper's 4. One star (the vertices are all alike)
// and the three kinds of Hamiltonian path, told apart by how many of the two long edges
// they use: both (1, √3/2, 1), one, in the middle (√3/2, 1, √3/2), none (√3/2 x 3).
TEST(TetOrbits, BccHasFourGroupsOfFour) {
  expect_partition(Cell::Bcc);
  const auto& g = tet::edge_groups(Cell::Bcc);
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].kind, TripleKind::Star);
  for (int i = 1; i < 4; ++i) EXPECT_EQ(g[i].kind, TripleKind::Quad);
  for (const auto& o : g) EXPECT_EQ(o.triples.size(), 4u);
  std::set<int> long_edges_used;
  for (int i = 1; i < 4; ++i) {
    const auto& t = g[i].triples[0];
    int n = 0;
    for (int e : t) n += e == tet::edge_between(0, 1) || e == tet::edge_between(2, 3);
    long_edges_used.insert(n);
  }
  EXPECT_EQ(long_edges_used, (std::set<int>{0, 1, 2}));
  EXPECT_EQ(g[group_of(Cell::Bcc, path_triple(2, 0, 1, 3))].triples.size(), 4u);
}

// Kuhn: 10 groups, not the paper's 9. The reversal pairs the 4 stars into 2 orbits and
// fixes 4 of the 12 paths (those with ends {0, 3} or {1, 2}): (12 + 4) / 2 = 8 path orbits.
TEST(TetOrbits, KuhnHasTenGroups) {
  expect_partition(Cell::Kuhn);
  const auto& g = tet::edge_groups(Cell::Kuhn);
  ASSERT_EQ(g.size(), 10u);
  std::vector<std::size_t> star_sizes, quad_sizes;
  for (const auto& o : g) (o.kind == TripleKind::Star ? star_sizes : quad_sizes).push_back(o.triples.size());
  EXPECT_EQ(star_sizes, (std::vector<std::size_t>{2, 2}));
  EXPECT_EQ(quad_sizes, (std::vector<std::size_t>{2, 2, 2, 1, 1, 2, 1, 1}));
  // The four fixed paths are the singleton orbits.
  std::set<EdgeTriple> singletons;
  for (const auto& o : g)
    if (o.triples.size() == 1) singletons.insert(o.triples[0]);
  EXPECT_EQ(singletons, (std::set<EdgeTriple>{path_triple(0, 1, 2, 3), path_triple(0, 2, 1, 3),
                                              path_triple(1, 0, 3, 2), path_triple(1, 3, 0, 2)}));
}

TEST(TetOrbits, Descriptions) {
  const auto& b = tet::edge_groups(Cell::Bcc);
  EXPECT_EQ(tet::describe(Cell::Bcc, b[0].triples[0], b[0].kind), "star at 0: 1, √3/2, √3/2 (angles 54.7°, 54.7°, 70.5°)");
  const int zigzag = group_of(Cell::Kuhn, path_triple(0, 1, 2, 3));
  EXPECT_EQ(tet::describe(Cell::Kuhn, path_triple(0, 1, 2, 3), TripleKind::Quad), "path 0-1-2-3: 1, 1, 1 (angles 90°, 90°)");
  EXPECT_EQ(tet::edge_groups(Cell::Kuhn)[zigzag].triples.size(), 1u);
}

// Why the paper says 9 for Kuhn. (a) No group of isometries can merge orbits: every Marching
// Tetrahedra triple touches all four vertices (a star its centre and the three others, a
// path is Hamiltonian), so an isometry taking one triple to another takes the tetrahedron
// to itself; the lattice's symmetries act through the stabilizer, which is the same group
// (LatticeStabilizerIsTheWholeIsometryGroup). (b) Classifying by edge lengths alone (a star by
// its three lengths, a path by its lengths in order, up to reversal) gives exactly 4 and 9:
// it merges the Kuhn orbits of the paths 0-2-1-3 and 2-0-1-3 (both √2, 1, √2), which are not
// congruent (angles 45°/45° against 45°/90°) and have different statistics.
TEST(PaperCounts, LengthPatternsGiveFourAndNine) {
  for (const auto& t : tet::mt_triples()) {
    const auto v = tet::triple_vertices(t.edges, t.kind);
    std::set<int> touched;
    for (int e : t.edges) touched.insert(tet::kEdgeVertices[e].begin(), tet::kEdgeVertices[e].end());
    EXPECT_EQ(touched.size(), 4u);
    EXPECT_EQ(std::set<int>(v.begin(), v.end()).size(), 4u);
  }
  std::map<Cell, std::size_t> classes;
  std::map<Cell, std::vector<std::set<int>>> merged;  // groups sharing a pattern
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    std::map<std::vector<int>, std::set<int>> by_pattern;
    const auto& groups = tet::edge_groups(cell);
    for (std::size_t g = 0; g < groups.size(); ++g)
      for (const auto& t : groups[g].triples) {
        const auto v = tet::triple_vertices(t, groups[g].kind);
        std::vector<int> pattern;
        if (groups[g].kind == TripleKind::Star) {
          pattern = {0, length_code(cell, v[0], v[1]), length_code(cell, v[0], v[2]), length_code(cell, v[0], v[3])};
          std::sort(pattern.begin() + 1, pattern.end());
        } else {
          std::vector<int> forward = {length_code(cell, v[0], v[1]), length_code(cell, v[1], v[2]),
                                      length_code(cell, v[2], v[3])};
          std::vector<int> backward(forward.rbegin(), forward.rend());
          pattern = std::min(forward, backward);
          pattern.insert(pattern.begin(), 1);
        }
        by_pattern[pattern].insert(static_cast<int>(g));
      }
    classes[cell] = by_pattern.size();
    for (const auto& [pattern, gs] : by_pattern)
      if (gs.size() > 1) merged[cell].push_back(gs);
  }
  EXPECT_EQ(classes[Cell::Bcc], 4u);   // the paper's 4
  EXPECT_EQ(classes[Cell::Kuhn], 9u);  // the paper's 9
  EXPECT_TRUE(merged[Cell::Bcc].empty());
  const std::set<int> pair = {group_of(Cell::Kuhn, path_triple(0, 2, 1, 3)), group_of(Cell::Kuhn, path_triple(2, 0, 1, 3))};
  ASSERT_EQ(merged[Cell::Kuhn].size(), 1u);
  EXPECT_EQ(merged[Cell::Kuhn][0], pair);
  // The merged orbits are not alike: their statistics differ.
  const auto& k = bounds(Cell::Kuhn);
  const int a = *pair.begin(), b = *pair.rbegin();
  EXPECT_GT(std::abs(k[a].mean - k[b].mean), 0.03);
}

// No two orbits have the same quality statistics either, so no reparameterisation
// merges groups (it would keep the distribution).
TEST(PaperCounts, AllOrbitsHaveDistinctStatistics) {
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const auto& s = bounds(cell);
    for (std::size_t i = 0; i < s.size(); ++i)
      for (std::size_t j = i + 1; j < s.size(); ++j) {
        const double d = std::abs(s[i].mean - s[j].mean) + std::abs(s[i].below_0_1 - s[j].below_0_1);
        EXPECT_GT(d, 1e-3) << cell_name(cell) << " " << i << " " << j;
      }
  }
}

// (c) A fixed Marching Tetrahedra table uses one triangulation per quad case, so only some
// quad triples. With the same diagonal for a case and its complement (8 tables), Kuhn has at
// most 7 groups, so 9 is impossible; choosing per case (64 tables) gives every count 5..10, 9
// for 16 tables. So 9 can also come from a particular table, but not from a symmetric one.
TEST(PaperCounts, GroupsUsedByFixedTriangulations) {
  struct QuadCase {
    std::array<int, 4> cycle;  // the quad's active edges in cyclic order
  };
  std::vector<QuadCase> cases;  // the 6 cases with two vertices inside, in mask order
  for (int mask = 1; mask < 15; ++mask) {
    if (__builtin_popcount(mask) != 2) continue;
    std::vector<int> in, out;
    for (int v = 0; v < 4; ++v) (((mask >> v) & 1) ? in : out).push_back(v);
    cases.push_back({{tet::edge_between(in[0], out[0]), tet::edge_between(out[0], in[1]),
                      tet::edge_between(in[1], out[1]), tet::edge_between(out[1], in[0])}});
  }
  ASSERT_EQ(cases.size(), 6u);
  const auto triangles = [](const QuadCase& c, int diagonal) {  // diagonal 0: cycle[0]-cycle[2]
    EdgeTriple t1 = {c.cycle[diagonal], c.cycle[diagonal + 1], c.cycle[diagonal + 2]};
    EdgeTriple t2 = {c.cycle[diagonal + 2], c.cycle[(diagonal + 3) % 4], c.cycle[diagonal]};
    std::sort(t1.begin(), t1.end());
    std::sort(t2.begin(), t2.end());
    return std::array<EdgeTriple, 2>{t1, t2};
  };
  // mask m and 15 - m have the same quad; the same diagonal joins the same two edges.
  const auto diagonal_edges = [](const QuadCase& c, int diagonal) {
    return std::set<int>{c.cycle[diagonal], c.cycle[diagonal + 2]};
  };
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    int stars = 0;
    for (const auto& o : tet::edge_groups(cell)) stars += o.kind == TripleKind::Star;
    std::map<std::size_t, int> per_case, symmetric;
    for (int choice = 0; choice < 64; ++choice) {
      std::set<int> used;
      for (int g = 0; g < stars; ++g) used.insert(g);
      for (int i = 0; i < 6; ++i)
        for (const auto& t : triangles(cases[i], (choice >> i) & 1)) used.insert(group_of(cell, t));
      ++per_case[used.size()];
      bool same_for_complement = true;  // the case and its complement split the quad alike
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
          if (i != j && std::set<int>(cases[i].cycle.begin(), cases[i].cycle.end()) ==
                            std::set<int>(cases[j].cycle.begin(), cases[j].cycle.end()))
            same_for_complement &= diagonal_edges(cases[i], (choice >> i) & 1) == diagonal_edges(cases[j], (choice >> j) & 1);
      if (same_for_complement) ++symmetric[used.size()];
    }
    int total = 0;
    for (const auto& [n, count] : symmetric) total += count;
    EXPECT_EQ(total, 8);
    if (cell == Cell::Kuhn) {
      EXPECT_EQ(per_case, (std::map<std::size_t, int>{{5, 2}, {6, 6}, {7, 14}, {8, 18}, {9, 16}, {10, 8}}));
      EXPECT_EQ(symmetric, (std::map<std::size_t, int>{{5, 2}, {6, 4}, {7, 2}}));
    } else {
      EXPECT_EQ(per_case, (std::map<std::size_t, int>{{3, 8}, {4, 56}}));
      EXPECT_EQ(symmetric, (std::map<std::size_t, int>{{3, 4}, {4, 4}}));
    }
  }
}

// ---- quality bounds (Table 5) ------------------------------------------------------------

TEST(TetBounds, EveryGroupDegeneratesAndTheStatisticsAreConsistent) {
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const auto& s = bounds(cell);
    ASSERT_EQ(s.size(), tet::edge_groups(cell).size());
    for (std::size_t g = 0; g < s.size(); ++g) {
      EXPECT_EQ(s[g].group, static_cast<int>(g));
      // Every triple has two edges at a common vertex: both cut points there give q = 0.
      EXPECT_LT(s[g].min, 1e-9) << cell_name(cell) << " " << g;
      EXPECT_NEAR(std::accumulate(s[g].histogram.begin(), s[g].histogram.end(), 0.0), 1.0, 1e-12);
      EXPECT_LE(s[g].below_0_05, s[g].below_0_1);
      EXPECT_LE(s[g].below_0_1, s[g].below_0_2);
      EXPECT_NEAR(s[g].below_0_2, s[g].histogram[0] + s[g].histogram[1] + s[g].histogram[2] + s[g].histogram[3], 1e-12);
      EXPECT_GT(s[g].mean, s[g].min);
      EXPECT_LT(s[g].mean, s[g].max);
    }
  }
}

TEST(TetBounds, ExtremaBoundEveryClosedGridSample) {
  constexpr int n = 21;
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const auto& s = bounds(cell);
    for (std::size_t g = 0; g < s.size(); ++g)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) {
            const double q = tet::tet_triangle_quality(cell, static_cast<int>(g), {i / (n - 1.0), j / (n - 1.0), k / (n - 1.0)});
            ASSERT_GE(q, s[g].min - 1e-9);
            ASSERT_LE(q, s[g].max + 1e-9) << cell_name(cell) << " " << g;
          }
  }
}

// The Kuhn path 0-1-2-3 is three mutually perpendicular unit edges in a zigzag: congruent to
// the cube's group 2, so it has the same statistics (Table 1's group 2, max 2(√2 - 1)).
TEST(TetBounds, KuhnZigzagIsTheCubesGroup2) {
  const int g = group_of(Cell::Kuhn, path_triple(0, 1, 2, 3));
  const auto& kuhn = bounds(Cell::Kuhn)[g];
  const auto cube = eg::group_bounds(2, false, kTestSamples);
  EXPECT_NEAR(kuhn.max, 2.0 * (std::sqrt(2.0) - 1.0), 1e-6);
  EXPECT_NEAR(kuhn.max, cube.max, 1e-9);
  EXPECT_NEAR(kuhn.mean, cube.mean, 1e-12);
  EXPECT_NEAR(kuhn.below_0_1, cube.below_0_1, 1e-9);
  for (int b = 0; b < 20; ++b) EXPECT_NEAR(kuhn.histogram[b], cube.histogram[b], 1e-9);
}

// Closed forms of the Kuhn maxima below 1. Groups 1 (star at 1) and 3 (path 1-0-2-3) have a
// 45-degree angle between two edges at a vertex and no better triangle than the isosceles one
// with that apex: 4 s (1 - s), s = sin(pi/8). Group 5 (path 1-0-3-2) at t = (1, 1/2, 0): the
// isosceles triangle with sides √3/2, √3/2, 1, q = 4 (√3 - 1) / 3.
TEST(TetBounds, KuhnMaximaBelowOne) {
  const auto& k = bounds(Cell::Kuhn);
  const double s = std::sin(3.14159265358979323846 / 8);
  EXPECT_NEAR(k[group_of(Cell::Kuhn, path_triple(1, 0, 2, 3))].max, 4 * s * (1 - s), 1e-7);
  EXPECT_NEAR(k[1].max, 4 * s * (1 - s), 1e-7);
  EXPECT_EQ(tet::triple_vertices(tet::edge_groups(Cell::Kuhn)[1].triples[0], TripleKind::Star)[0], 1);
  const int g5 = group_of(Cell::Kuhn, path_triple(1, 0, 3, 2));
  EXPECT_NEAR(k[g5].max, 4 * (std::sqrt(3.0) - 1) / 3, 1e-7);
  EXPECT_NEAR(tet::tet_triangle_quality(Cell::Kuhn, g5, {1, 0.5, 0}), 4 * (std::sqrt(3.0) - 1) / 3, 1e-12);
}

// Every path a-b-c-d has a segment of distinct collinear cut points (t at b on a-b, at c on
// c-d, anything on b-c), like the cube's group 2, so q is small on a fat region; a star's
// cut points are collinear only where two of them meet at the centre. So in both cells
// every quad group has more bad triangles than every star group.
TEST(TetBounds, PathsHaveMoreBadTrianglesThanStars) {
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const auto& s = bounds(cell);
    const auto& g = tet::edge_groups(cell);
    double worst_star = 0, best_path = 1;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (g[i].kind == TripleKind::Star) worst_star = std::max(worst_star, s[i].below_0_05);
      else best_path = std::min(best_path, s[i].below_0_05);
    }
    EXPECT_LT(3 * worst_star, best_path) << cell_name(cell);
    // The segment for the path 1-0-2-3: t = (0, any, 0) puts all three cut points on edge 0-2.
    const int path = group_of(cell, path_triple(1, 0, 2, 3));
    const auto& rep = g[path].triples[0];
    ASSERT_EQ(rep, path_triple(1, 0, 2, 3));  // edges 01, 02, 23 ascending: t0 on 01, t1 on 02, t2 on 23
    for (double t : {0.2, 0.5, 0.8}) EXPECT_LT(tet::tet_triangle_quality(cell, path, {0, t, 0}), 1e-12);
  }
}

// The statistics do not depend on the orbit member: an isometry permutes the edges and may
// reverse them (t -> 1 - t), which maps a grid symmetric about 1/2 to itself.
TEST(TetBounds, QualityDistributionIsTheSameOnEveryOrbitMember) {
  constexpr int n = 6;
  for (Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const auto& v = tet::tetrahedron(cell);
    const auto qualities = [&](const EdgeTriple& e) {
      std::vector<double> q;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) {
            const std::array<double, 3> t = {(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n};
            std::array<eg::Point3d, 3> p;
            for (int m = 0; m < 3; ++m)
              for (int c = 0; c < 3; ++c) {
                const double a = v[tet::kEdgeVertices[e[m]][0]][c], b = v[tet::kEdgeVertices[e[m]][1]][c];
                p[m][c] = a + t[m] * (b - a);
              }
            q.push_back(eg::radius_ratio(p[0], p[1], p[2]));
          }
      std::sort(q.begin(), q.end());
      return q;
    };
    for (const auto& o : tet::edge_groups(cell)) {
      const auto reference = qualities(o.triples.front());
      for (const auto& t : o.triples) {
        const auto q = qualities(t);
        for (std::size_t i = 0; i < q.size(); ++i) ASSERT_NEAR(q[i], reference[i], 1e-12);
      }
    }
  }
}

// The paper: "the BCC edge groups have superior quality if compared to the Kuhn
// counterparts". The minimum cannot show it: it is 0 for every group of both cells (above).
// The rest does: BCC's worst group has fewer bad triangles than Kuhn's worst, fewer over all
// 16 triples weighted alike, a higher mean, and every BCC group reaches q = 1 while four Kuhn
// groups cannot.
TEST(TetBounds, BccIsBetterThanKuhn) {
  const auto& b = bounds(Cell::Bcc);
  const auto& k = bounds(Cell::Kuhn);
  const auto worst = [](const std::vector<eg::GroupStats>& s, double eg::GroupStats::*field) {
    double w = 0;
    for (const auto& g : s) w = std::max(w, g.*field);
    return w;
  };
  const auto over_triples = [](Cell cell, double eg::GroupStats::*field) {
    double sum = 0;
    const auto& s = bounds(cell);
    for (std::size_t g = 0; g < s.size(); ++g) sum += s[g].*field * tet::edge_groups(cell)[g].triples.size();
    return sum / 16.0;
  };
  for (auto field : {&eg::GroupStats::below_0_05, &eg::GroupStats::below_0_1, &eg::GroupStats::below_0_2}) {
    EXPECT_LT(worst(b, field), worst(k, field));
    EXPECT_LT(over_triples(Cell::Bcc, field), over_triples(Cell::Kuhn, field));
  }
  EXPECT_LT(worst(b, &eg::GroupStats::below_0_1), 0.06);
  EXPECT_GT(worst(k, &eg::GroupStats::below_0_1), 0.09);
  EXPECT_GT(over_triples(Cell::Bcc, &eg::GroupStats::mean), over_triples(Cell::Kuhn, &eg::GroupStats::mean) + 0.05);
  double worst_mean_b = 1, worst_mean_k = 1;
  for (const auto& g : b) worst_mean_b = std::min(worst_mean_b, g.mean);
  for (const auto& g : k) worst_mean_k = std::min(worst_mean_k, g.mean);
  EXPECT_GT(worst_mean_b, worst_mean_k + 0.1);
  for (const auto& g : b) EXPECT_NEAR(g.max, 1.0, 1e-6);
  EXPECT_EQ(std::count_if(k.begin(), k.end(), [](const eg::GroupStats& g) { return g.max < 0.99; }), 4);
  EXPECT_LT(worst(b, &eg::GroupStats::min), 1e-9);
  EXPECT_LT(worst(k, &eg::GroupStats::min), 1e-9);
}

TEST(TetBounds, Validation) {
  EXPECT_THROW(tet::tet_group_bounds(Cell::Bcc, 4, 11), eg::Error);
  EXPECT_THROW(tet::tet_group_bounds(Cell::Kuhn, -1, 11), eg::Error);
  EXPECT_THROW(tet::tet_group_bounds(Cell::Kuhn, 0, 1), eg::Error);
  EXPECT_THROW(tet::tet_triangle_quality(Cell::Kuhn, 10, {0.5, 0.5, 0.5}), eg::Error);
  const auto a = tet::tet_groups_bounds(Cell::Kuhn, 13), b = tet::tet_groups_bounds(Cell::Kuhn, 13);
  for (std::size_t g = 0; g < a.size(); ++g) {
    EXPECT_EQ(a[g].mean, b[g].mean);
    EXPECT_EQ(a[g].min, b[g].min);
    EXPECT_EQ(a[g].histogram, b[g].histogram);
  }
}

// ---- the CLI -------------------------------------------------------------------------------

void expect_rows(const nlohmann::json& rows, std::size_t count) {
  ASSERT_EQ(rows.size(), count);
  for (std::size_t g = 0; g < count; ++g) {
    const auto& row = rows[g];
    EXPECT_EQ(row.size(), 8u);
    EXPECT_EQ(row["group"].get<std::size_t>(), g);
    for (const char* key : {"min", "max", "mean", "below_0_05", "below_0_1", "below_0_2"})
      EXPECT_TRUE(row[key].is_number()) << key;
    ASSERT_EQ(row["histogram"].size(), 20u);
    double sum = 0;
    for (const auto& x : row["histogram"]) sum += x.get<double>();
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
}

TEST(GroupsCommandTet, JsonPerCell) {
  for (const auto& [cell, count] : std::vector<std::pair<std::string, std::size_t>>{{"bcc", 4}, {"kuhn", 10}}) {
    const auto r = eg::test::run_cli("groups --cell " + cell + " --json --samples 11");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j.size(), 1u);
    ASSERT_TRUE(j.contains(cell));
    expect_rows(j[cell], count);
  }
  const auto all = eg::test::run_cli("groups --cell all --json --samples 11");
  ASSERT_EQ(all.exit_code, 0) << all.err;
  const auto j = nlohmann::ordered_json::parse(all.out);  // keeps the printed order
  std::vector<std::string> keys;
  for (const auto& item : j.items()) keys.push_back(item.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"cube", "cube_transformed", "bcc", "kuhn"}));
  expect_rows(j["kuhn"], 10);
}

TEST(GroupsCommandTet, CubeIsStillTheDefault) {
  const auto plain = eg::test::run_cli("groups --json --samples 11");
  const auto cube = eg::test::run_cli("groups --cell cube --json --samples 11");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(plain.out, cube.out);
  const auto j = nlohmann::json::parse(plain.out);
  EXPECT_EQ(j.size(), 2u);
  EXPECT_TRUE(j.contains("cube") && j.contains("cube_transformed"));
}

TEST(GroupsCommandTet, TextListsTheGroups) {
  const auto r = eg::test::run_cli("groups --cell bcc --samples 11");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int rows = 0;
  for (std::size_t at = 0; (at = r.out.find('|', at)) != std::string::npos; at = r.out.find('\n', at)) ++rows;
  EXPECT_EQ(rows, 4);
  EXPECT_NE(r.out.find("star at 0"), std::string::npos);
  EXPECT_EQ(eg::test::run_cli("groups --cell octahedron").exit_code, 2);
}

}  // namespace
