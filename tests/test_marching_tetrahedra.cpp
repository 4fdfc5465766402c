// Marching Tetrahedra on the Kuhn and BCC lattices: every triangle checked against an
// independent enumeration of the lattice's tetrahedra (its edges, winding along -grad f
// of the tetrahedron's linear interpolant, edge group, cut points), closed analytic
// surfaces with and without displacement, determinism, NaNs, the public dispatch.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"
#include "engine/marching_cubes.h"
#include "engine/quality_tally.h"
#include "engine/marching_tetrahedra.h"
#include "engine/tet_groups.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::sphere_field;
using test::torus_field;
using test::view_of;
using V3 = std::array<double, 3>;

V3 vertex(const Mesh& m, std::uint32_t i) { return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]}; }
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 triangle_normal(const Mesh& m, std::size_t t) {
  const V3 a = vertex(m, m.triangles[3 * t]), b = vertex(m, m.triangles[3 * t + 1]), c = vertex(m, m.triangles[3 * t + 2]);
  return cross(sub(b, a), sub(c, a));
}
V3 centroid(const Mesh& m, std::size_t t) {
  V3 c{0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const V3 p = vertex(m, m.triangles[3 * t + k]);
    for (int a = 0; a < 3; ++a) c[a] += p[a] / 3;
  }
  return c;
}

// ---- an independent enumeration of the lattices' tetrahedra ---------------------------
// Lattice points as twice their grid coordinates (centres are odd in every axis).
using Key = std::array<int, 3>;

struct RefTet {
  std::array<Key, 4> p;  // numbered as the canonical tetrahedron of engine/tet_groups.h
};

std::vector<RefTet> reference_tets(Cell cell, const Dims& n) {
  std::vector<RefTet> out;
  for (int z = 0; z + 1 < n[2]; ++z)
    for (int y = 0; y + 1 < n[1]; ++y)
      for (int x = 0; x + 1 < n[0]; ++x) {
        const Key base{2 * x, 2 * y, 2 * z};
        if (cell == Cell::Kuhn) {
          std::array<int, 3> axes{0, 1, 2};
          do {
            RefTet t;
            Key k = base;
            t.p[0] = k;
            for (int i = 0; i < 3; ++i) {
              k[axes[i]] += 2;
              t.p[i + 1] = k;
            }
            out.push_back(t);
          } while (std::next_permutation(axes.begin(), axes.end()));
        } else {
          // The face between this cell and its +a neighbour, when that cell exists.
          for (int a = 0; a < 3; ++a) {
            const Key c1{base[0] + 1, base[1] + 1, base[2] + 1};
            Key c2 = c1;
            c2[a] += 2;
            if (c2[a] > 2 * (n[a] - 1)) continue;
            for (int u = 0; u < 3; ++u) {
              if (u == a) continue;
              const int w = 3 - a - u;
              for (int s = 0; s < 2; ++s) {
                Key p0 = base;
                p0[a] += 2;
                p0[w] += 2 * s;
                Key p1 = p0;
                p1[u] += 2;
                out.push_back({{p0, p1, c1, c2}});
              }
            }
          }
        }
      }
  return out;
}

double field_at(const std::vector<float>& f, const Dims& n, const Key& k) {
  auto at = [&](int x, int y, int z) { return double(f[std::size_t(x + n[0] * (y + n[1] * z))]); };
  if (k[0] % 2 == 0) return at(k[0] / 2, k[1] / 2, k[2] / 2);
  const int x = k[0] / 2, y = k[1] / 2, z = k[2] / 2;
  double s = 0;
  for (int o = 0; o < 8; ++o) s += at(x + (o & 1), y + (o >> 1 & 1), z + (o >> 2 & 1));
  return s / 8;
}

V3 point(const Key& k) { return {k[0] / 2.0, k[1] / 2.0, k[2] / 2.0}; }

int reference_group(Cell cell, const RefTet& t, const std::array<std::pair<Key, Key>, 3>& edges) {
  std::array<int, 3> local{};
  for (int i = 0; i < 3; ++i) {
    int a = -1, b = -1;
    for (int v = 0; v < 4; ++v) {
      if (t.p[v] == edges[i].first) a = v;
      if (t.p[v] == edges[i].second) b = v;
    }
    local[i] = tet::edge_between(a, b);
  }
  std::sort(local.begin(), local.end());
  const auto& groups = tet::edge_groups(cell);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const auto& tr : groups[g].triples)
      if (tr == local) return int(g);
  return -1;
}

MarchingTetrahedraParams params(Cell cell, double gain = 0.0, double iso = 0.0) {
  MarchingTetrahedraParams p;
  p.cell = cell;
  p.isovalue = iso;
  p.cut.gain = gain;
  p.face_groups = true;
  return p;
}

// Kuhn and BCC, each without and with the paper's displacement.
class EveryLattice : public ::testing::TestWithParam<std::tuple<Cell, double>> {
 protected:
  Cell cell() const { return std::get<0>(GetParam()); }
  double gain() const { return std::get<1>(GetParam()); }
  MarchingTetrahedraParams params(double iso = 0.0) const { return eg::params(cell(), gain(), iso); }
};
INSTANTIATE_TEST_SUITE_P(Lattices, EveryLattice,
                         ::testing::Combine(::testing::Values(Cell::Kuhn, Cell::Bcc), ::testing::Values(0.0, 0.3)),
                         [](const auto& info) {
                           return std::string(cell_name(std::get<0>(info.param))) +
                                  (std::get<1>(info.param) > 0 ? "_displaced" : "_plain");
                         });

// Every triangle of the field: its three vertices lie on three active edges of one
// lattice tetrahedron, at the cut point of the policy; it winds along -grad f of that
// tetrahedron's linear interpolant; its face group is the tetrahedron's edge group. Every
// active edge of a tetrahedron has exactly one vertex, and every tetrahedron has its
// Marching Tetrahedra triangle count.
void check_against_reference(Cell cell, double gain, const std::vector<float>& f, const Dims& n, double iso,
                             std::set<int>& groups_seen) {
  const Mesh m = marching_tetrahedra(view_of(f, n), eg::params(cell, gain, iso));
  ASSERT_EQ(m.face_groups.size(), m.triangle_count());

  // Reference: active edges and triangle count.
  const auto tets = reference_tets(cell, n);
  std::map<std::pair<Key, Key>, int> active_edges;  // edge -> vertex (-1 until found)
  std::map<std::array<Key, 4>, std::size_t> by_points;
  std::size_t expected_triangles = 0;
  for (std::size_t i = 0; i < tets.size(); ++i) {
    const RefTet& t = tets[i];
    int below = 0;
    for (int v = 0; v < 4; ++v) below += field_at(f, n, t.p[v]) < iso;
    expected_triangles += below == 2 ? 2 : (below == 1 || below == 3) ? 1 : 0;
    for (const auto& e : tet::kEdgeVertices) {
      const Key a = t.p[e[0]], b = t.p[e[1]];
      if ((field_at(f, n, a) < iso) != (field_at(f, n, b) < iso)) active_edges[std::minmax(a, b)] = -1;
    }
    std::array<Key, 4> sorted = t.p;
    std::sort(sorted.begin(), sorted.end());
    by_points[sorted] = i;
  }
  EXPECT_EQ(m.triangle_count(), expected_triangles);
  ASSERT_EQ(m.vertex_count(), active_edges.size());

  // Each vertex on exactly one active edge, at the cut point.
  std::vector<std::pair<Key, Key>> edge_of(m.vertex_count());
  for (std::uint32_t v = 0; v < m.vertex_count(); ++v) {
    const V3 p = vertex(m, v);
    int matches = 0;
    for (auto& [edge, owner] : active_edges) {
      const V3 a = point(edge.first), b = point(edge.second), d = sub(b, a);
      const double t = dot(sub(p, a), d) / dot(d, d);
      V3 off = sub(p, a);
      for (int k = 0; k < 3; ++k) off[k] -= t * d[k];
      if (!(t > 0 && t < 1) || dot(off, off) > 1e-10) continue;
      ++matches;
      EXPECT_EQ(owner, -1) << "two vertices on one edge";
      owner = int(v);
      edge_of[v] = edge;
      const double fa = field_at(f, n, edge.first), fb = field_at(f, n, edge.second);
      double expect = linear_cut(fa, fb, iso);
      if (gain > 0) expect = clamp_cut(perlin_gain(gain, expect));
      EXPECT_NEAR(t, expect, 1e-5);
    }
    ASSERT_EQ(matches, 1) << "vertex " << v;
  }

  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    std::array<std::pair<Key, Key>, 3> e;
    std::set<Key> pts;
    for (int k = 0; k < 3; ++k) {
      e[k] = edge_of[m.triangles[3 * t + k]];
      pts.insert(e[k].first);
      pts.insert(e[k].second);
    }
    ASSERT_EQ(pts.size(), 4u) << "triangle " << t << " is not inside one tetrahedron";
    std::array<Key, 4> sorted;
    std::copy(pts.begin(), pts.end(), sorted.begin());
    const auto it = by_points.find(sorted);
    ASSERT_NE(it, by_points.end()) << "triangle " << t << " is in no lattice tetrahedron";
    const RefTet& tet = tets[it->second];
    // grad f of the linear interpolant: solve [p1-p0; p2-p0; p3-p0] g = [f1-f0, ...].
    V3 r[3];
    double df[3];
    for (int i = 0; i < 3; ++i) {
      r[i] = sub(point(tet.p[i + 1]), point(tet.p[0]));
      df[i] = field_at(f, n, tet.p[i + 1]) - field_at(f, n, tet.p[0]);
    }
    const double det = dot(r[0], cross(r[1], r[2]));
    const V3 c12 = cross(r[1], r[2]), c20 = cross(r[2], r[0]), c01 = cross(r[0], r[1]);
    V3 g;
    for (int a = 0; a < 3; ++a) g[a] = (df[0] * c12[a] + df[1] * c20[a] + df[2] * c01[a]) / det;
    EXPECT_LT(dot(triangle_normal(m, t), g), 0) << "triangle " << t << " faces up the gradient";
    const int group = reference_group(cell, tet, e);
    ASSERT_GE(group, 0);
    EXPECT_EQ(m.face_groups[t], group);
    groups_seen.insert(group);
  }
}

TEST_P(EveryLattice, EveryTriangleMatchesTheReferenceTetrahedra) {
  const Dims n{6, 5, 4};
  std::set<int> groups_seen;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> f(std::size_t(n[0] * n[1] * n[2]));
    for (float& x : f) x = u(rng);
    check_against_reference(cell(), gain(), f, n, 0.5, groups_seen);
  }
  EXPECT_EQ(int(groups_seen.size()), edge_group_count(cell())) << "not every edge group occurred";
}

// The kernel skips blocks of 16 samples whose neighbourhood is on one side: noise in
// small spots at the block seams (x = 15..17, 31..33) and at the volume's faces, 1
// elsewhere, must still match the reference exactly.
TEST_P(EveryLattice, SkippedBlocksLoseNothing) {
  const Dims n{37, 9, 8};
  std::set<int> groups_seen;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> f(std::size_t(n[0] * n[1] * n[2]), 1.0f);
    std::uniform_int_distribution<int> pick(0, 5);
    for (int spot = 0; spot < 6; ++spot) {
      const int xs[6] = {0, 15, 16, 17, 32, 35};
      const int x0 = xs[pick(rng)], y0 = int(rng() % 8), z0 = int(rng() % 7);
      for (int z = z0; z < std::min<int>(int(n[2]), z0 + 2); ++z)
        for (int y = y0; y < std::min<int>(int(n[1]), y0 + 2); ++y)
          for (int x = x0; x < std::min<int>(int(n[0]), x0 + 2); ++x) f[std::size_t(x + n[0] * (y + n[1] * z))] = u(rng);
    }
    check_against_reference(cell(), gain(), f, n, 0.5, groups_seen);
  }
}

TEST_P(EveryLattice, SphereIsWatertightGenusZeroAndOnTheSurface) {
  const Dims dims{64, 64, 64};
  const V3 c{31.7, 32.3, 31.9};
  const double r = 24.0;
  const auto f = sphere_field(dims, c, r);
  const Mesh m = marching_tetrahedra(view_of(f, dims), params());
  const QualityReport q = measure_quality(m);
  EXPECT_GT(m.triangle_count(), 10000u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.unreferenced_vertices, 0u);
  EXPECT_EQ(q.degenerate, 0u);
  EXPECT_EQ(q.euler_characteristic, 2);
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    const V3 d = sub(vertex(m, std::uint32_t(i)), c);
    ASSERT_NEAR(std::sqrt(dot(d, d)), r, 0.01 * r);
  }
  // f grows outward, so -grad f and every triangle normal point inward.
  for (std::size_t t = 0; t < m.triangle_count(); ++t) ASSERT_LT(dot(triangle_normal(m, t), sub(centroid(m, t), c)), 0);
  for (std::uint8_t g : m.face_groups) ASSERT_LT(int(g), edge_group_count(cell()));
}

TEST_P(EveryLattice, BrightObjectFacesOutward) {
  const Dims dims{40, 40, 40};
  const V3 c{19.5, 20.25, 19.75};
  auto f = sphere_field(dims, c, 14.0);
  for (float& x : f) x = -x;  // high inside, like bone in CT
  const Mesh m = marching_tetrahedra(view_of(f, dims), params());
  ASSERT_GT(m.triangle_count(), 0u);
  for (std::size_t t = 0; t < m.triangle_count(); ++t) ASSERT_GT(dot(triangle_normal(m, t), sub(centroid(m, t), c)), 0);
}

TEST_P(EveryLattice, TorusIsWatertightGenusOne) {
  const Dims dims{72, 72, 40};
  const auto f = torus_field(dims, {35.6, 36.2, 19.7}, 22.0, 8.0);
  const Mesh m = marching_tetrahedra(view_of(f, dims), params());
  const QualityReport q = measure_quality(m);
  EXPECT_GT(m.triangle_count(), 5000u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.euler_characteristic, 0);
}

// Noise: interior mesh edges have two triangles, traversed in opposite directions
// (consistent winding everywhere); boundary edges only where the tetrahedra end (the
// volume's faces for Kuhn, the boundary pyramids within half a cell of them for BCC).
TEST_P(EveryLattice, RandomFieldIsCrackFreeAndConsistentlyWound) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const Dims dims{17, 13, 11};
  std::vector<float> f(std::size_t(dims[0] * dims[1] * dims[2]));
  for (float& x : f) x = u(rng);
  const Mesh m = marching_tetrahedra(view_of(f, dims), params(0.5));
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) ++directed[{m.triangles[3 * t + k], m.triangles[3 * t + (k + 1) % 3]}];
  const double reach = cell() == Cell::Kuhn ? 0.0 : 0.5;
  auto near_volume_face = [&](std::uint32_t v) {
    const V3 p = vertex(m, v);
    for (int a = 0; a < 3; ++a)
      if (p[a] <= reach + 1e-6 || p[a] >= double(dims[a] - 1) - reach - 1e-6) return true;
    return false;
  };
  int boundary = 0;
  for (const auto& [e, count] : directed) {
    ASSERT_EQ(count, 1) << "an edge traversed twice in one direction";
    if (!directed.count({e.second, e.first})) {
      ++boundary;
      EXPECT_TRUE(near_volume_face(e.first) && near_volume_face(e.second));
    }
  }
  EXPECT_GT(boundary, 0);
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.unreferenced_vertices, 0u);
}

TEST_P(EveryLattice, SameArraysForAnyThreadCount) {
  const Dims dims{61, 47, 53};
  const auto f = test::wavy_field(dims);
  std::vector<Mesh> meshes;
  for (int threads : {1, 2, 8}) {
    MarchingTetrahedraParams p = params();
    p.normals = true;
    tbb::task_arena arena(threads);  // the kernel runs in its caller's arena
    meshes.push_back(arena.execute([&] { return marching_tetrahedra(view_of(f, dims), p); }));
  }
  ASSERT_GT(meshes[0].triangle_count(), 1000u);
  for (std::size_t i = 1; i < meshes.size(); ++i) EXPECT_TRUE(test::identical(meshes[i], meshes[0])) << i;
}

TEST_P(EveryLattice, SamplesOnTheIsovalueMakeNoHolesNorDuplicates) {
  const Dims dims{30, 30, 30};
  const auto f = test::rounded_distance_field(dims, {14.5, 15.0, 14.0});
  ASSERT_GT(std::count(f.begin(), f.end(), std::uint8_t(10)), 100);
  const Mesh m = marching_tetrahedra(VolumeView{f.data(), dims, VoxelType::UInt8}, params(10.0));
  const QualityReport q = measure_quality(m);
  EXPECT_GT(m.triangle_count(), 500u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.degenerate, 0u);
  EXPECT_EQ(q.euler_characteristic, 2);
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const V3 p = vertex(m, std::uint32_t(v));
    const bool on_grid = std::round(p[0]) == p[0] && std::round(p[1]) == p[1] && std::round(p[2]) == p[2];
    const bool on_centre = std::round(p[0] - 0.5) == p[0] - 0.5 && std::round(p[1] - 0.5) == p[1] - 0.5 &&
                           std::round(p[2] - 0.5) == p[2] - 0.5;
    ASSERT_FALSE(on_grid || (cell() == Cell::Bcc && on_centre)) << "vertex " << v << " on a lattice point";
  }
}

// A NaN sample removes exactly the triangles of the tetrahedra touching it (for BCC also
// through the centres of its 8 cells); every other triangle is unchanged.
TEST_P(EveryLattice, NaNRemovesOnlyTheTetrahedraTouchingIt) {
  const Dims dims{32, 32, 32};
  auto f = sphere_field(dims, {15.6, 16.1, 15.8}, 10.0);
  const Mesh clean = marching_tetrahedra(view_of(f, dims), params());
  const std::size_t hole = std::size_t(26 + 32 * (16 + 32 * 16));
  ASSERT_LT(std::abs(f[hole]), 1.0f);
  f[hole] = std::nanf("");
  const Mesh m = marching_tetrahedra(view_of(f, dims), params());
  EXPECT_LT(m.triangle_count(), clean.triangle_count());
  for (float c : m.positions) ASSERT_TRUE(std::isfinite(c));
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.unreferenced_vertices, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_GT(q.boundary_edges, 0u);
  using Tri = std::array<std::array<float, 3>, 3>;
  auto triangles = [](const Mesh& mesh) {
    std::multiset<Tri> out;
    for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
      Tri tri;
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) tri[k][a] = mesh.positions[3 * mesh.triangles[3 * t + k] + a];
      std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
      out.insert(tri);
    }
    return out;
  };
  const auto before = triangles(clean), after = triangles(m);
  std::vector<Tri> gone;
  std::set_difference(before.begin(), before.end(), after.begin(), after.end(), std::back_inserter(gone));
  EXPECT_EQ(before.size() - gone.size(), after.size()) << "the NaN mesh has a triangle the clean one has not";
  const double reach = cell() == Cell::Kuhn ? 1.0 : 1.5;  // the tetrahedra at the NaN
  for (const Tri& t : gone)
    for (const auto& p : t)
      EXPECT_TRUE(std::abs(p[0] - 26) < reach + 1e-6 && std::abs(p[1] - 16) < reach + 1e-6 && std::abs(p[2] - 16) < reach + 1e-6);
  // All-NaN and NaN-free-but-constant volumes are empty.
  std::vector<float> nan(4 * 4 * 4, std::nanf(""));
  EXPECT_EQ(marching_tetrahedra(view_of(nan, {4, 4, 4}), params()).vertex_count(), 0u);
}

TEST_P(EveryLattice, WorldCoordinatesAndNormals) {
  const Dims dims{24, 20, 18};
  const auto f = sphere_field(dims, {11.3, 9.7, 8.6}, 6.0);
  MarchingTetrahedraParams p = params();
  const Mesh unit = marching_tetrahedra(view_of(f, dims), p);
  p.normals = true;
  for (const Vec3 s : {Vec3{1, 1, 1}, Vec3{0.5, 2.0, 1.4}}) {
    const Vec3 o{-10.0, 3.0, 100.0};
    const bool iso = s[0] == s[1] && s[1] == s[2];
    SCOPED_TRACE(iso ? "unit spacing" : "anisotropic spacing");
    const Mesh world = marching_tetrahedra(view_of(f, dims, s, o), p);
    ASSERT_EQ(unit.positions.size(), world.positions.size());
    EXPECT_TRUE(unit.triangles == world.triangles || !iso);  // the quad diagonals may change with the shape
    for (std::size_t i = 0; i < unit.positions.size(); ++i)
      ASSERT_NEAR(world.positions[i], o[i % 3] + s[i % 3] * unit.positions[i], 1e-4);
    ASSERT_EQ(world.normals.size(), world.positions.size());
    for (std::size_t v = 0; v < world.vertex_count(); ++v) {
      const V3 n{world.normals[3 * v], world.normals[3 * v + 1], world.normals[3 * v + 2]};
      ASSERT_NEAR(dot(n, n), 1.0, 1e-5);
    }
    // Vertex normals (-grad f) agree with the winding. On the stretched grid a tilted
    // triangle can stand almost edge-on to its vertices' normals, so there only on average.
    double sum = 0, worst = 1;
    for (std::size_t t = 0; t < world.triangle_count(); ++t) {
      const V3 tn = triangle_normal(world, t);
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = world.triangles[3 * t + k];
        const V3 n{world.normals[3 * v], world.normals[3 * v + 1], world.normals[3 * v + 2]};
        const double c = dot(n, tn) / std::sqrt(dot(tn, tn));
        sum += c;
        worst = std::min(worst, c);
      }
    }
    EXPECT_GT(sum / (3.0 * double(world.triangle_count())), 0.9);
    if (iso) {
      EXPECT_GT(worst, 0.5);
    }
  }
}

TEST_P(EveryLattice, ProgressReportsAndCancels) {
  const Dims dims{48, 48, 48};
  const auto f = sphere_field(dims, {23.5, 23.5, 23.5}, 16.0);
  double last = -1;
  MarchingTetrahedraParams p = params();
  p.progress = [&](double x) {
    EXPECT_GE(x, last);
    last = x;
    return true;
  };
  marching_tetrahedra(view_of(f, dims), p);
  EXPECT_EQ(last, 1.0);
  p.progress = [](double) { return false; };
  try {
    marching_tetrahedra(view_of(f, dims), p);
    FAIL() << "expected cancellation";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
  }
}

// The public entry point dispatches on ExtractOptions::cell.
TEST_P(EveryLattice, ExtractDispatchesOnTheCell) {
  const Dims dims{30, 28, 26};
  const auto f = sphere_field(dims, {14.2, 13.9, 12.7}, 9.0);
  ExtractOptions o = ExtractOptions::plain(0.0, cell());
  o.displace = gain();
  o.face_groups = true;
  ExtractStats stats;
  const Mesh a = extract(view_of(f, dims), o, &stats);
  const Mesh b = marching_tetrahedra(view_of(f, dims), params());
  EXPECT_TRUE(a.positions == b.positions);
  EXPECT_TRUE(a.triangles == b.triangles);
  EXPECT_TRUE(a.face_groups == b.face_groups);
  if (gain() > 0) {
    EXPECT_GT(stats.vertices_moved, 0u);
    EXPECT_GT(stats.max_displacement, 0.0);
    EXPECT_LT(stats.max_displacement, 0.5);
  } else {
    EXPECT_EQ(stats.vertices_moved, 0u);
  }
  o.macet = Macet::Projection;
  try {
    extract(view_of(f, dims), o);
    FAIL() << "Macet on tetrahedra should be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Unsupported);
  }
}

// Kuhn's axis edges are the grid edges with Marching Cubes' cut rule: every Marching
// Cubes vertex is a Kuhn vertex, bit for bit.
TEST(Kuhn, AxisEdgeVerticesAreTheCubeVertices) {
  const Dims dims{40, 38, 36};
  const auto f = sphere_field(dims, {19.3, 18.8, 17.6}, 13.0);
  for (double gain : {0.0, 0.3}) {
    MarchingCubesParams mc;
    mc.cut.gain = gain;
    const Mesh cube = marching_cubes(view_of(f, dims), mc);
    const Mesh kuhn = marching_tetrahedra(view_of(f, dims), params(Cell::Kuhn, gain));
    std::set<std::array<float, 3>> kv;
    for (std::size_t v = 0; v < kuhn.vertex_count(); ++v)
      kv.insert({kuhn.positions[3 * v], kuhn.positions[3 * v + 1], kuhn.positions[3 * v + 2]});
    ASSERT_GT(kuhn.vertex_count(), cube.vertex_count());
    for (std::size_t v = 0; v < cube.vertex_count(); ++v)
      ASSERT_TRUE(kv.count({cube.positions[3 * v], cube.positions[3 * v + 1], cube.positions[3 * v + 2]})) << v;
  }
}

TEST(Tetrahedra, RefusesBadInput) {
  std::vector<float> f(8, 1.0f);
  ExtractOptions o = ExtractOptions::plain(std::nan(""), Cell::Bcc);
  EXPECT_THROW(extract(view_of(f, {2, 2, 2}), o), Error);  // validated once, for every kernel
  MarchingTetrahedraParams p;
  p.cell = Cell::Bcc;
  p.isovalue = 0.5;
  EXPECT_EQ(marching_tetrahedra(view_of(f, {2, 2, 2}), p).triangle_count(), 0u);  // one cell: no BCC face
  std::vector<float> slab(5 * 6, 0.0f);
  EXPECT_EQ(marching_tetrahedra(view_of(slab, {5, 6, 1}), p).triangle_count(), 0u);
  EXPECT_EQ(edge_group_count(Cell::Cube), 8);
  EXPECT_EQ(edge_group_count(Cell::Kuhn), 10);
  EXPECT_EQ(edge_group_count(Cell::Bcc), 4);
}

TEST(Tetrahedra, FaceGroupCountsCoverEveryTriangle) {
  const Dims dims{40, 40, 40};
  const auto f = sphere_field(dims, {19.6, 20.2, 19.9}, 13.0);
  for (Cell cell : {Cell::Kuhn, Cell::Bcc}) {
    const Mesh m = marching_tetrahedra(view_of(f, dims), params(cell));
    const EdgeGroupReport c = edge_group_histogram(m, edge_group_count(cell), 100);
    std::size_t all = 0, worst = 0;
    for (std::size_t n : c.all) all += n;
    for (std::size_t n : c.worst) worst += n;
    EXPECT_EQ(all, m.triangle_count());
    EXPECT_EQ(worst, 100u);
  }
}

// `edgegroups extract --cell`: the stats name the cell and count the lattice's groups;
// Macet is refused for tetrahedra only when asked for explicitly.
TEST(Cli, ExtractWithTetrahedralCells) {
  test::TempDir tmp;
  const int n = 24;
  const auto f = sphere_field({n, n, n}, {n / 2.0 - 0.3, n / 2.0 + 0.2, n / 2.0 - 0.1}, n / 3.0);
  const std::string raw = tmp.file("ball_24x24x24_float32.raw");
  test::write_file(raw, std::string(reinterpret_cast<const char*>(f.data()), f.size() * sizeof(float)));
  for (const std::string cell : {"cube", "kuhn", "bcc"}) {
    SCOPED_TRACE(cell);
    const auto r = test::run_cli("extract '" + raw + "' -o '" + tmp.file(cell + ".ply") + "' --iso 0 --cell " + cell +
                                 " --stats '" + tmp.file(cell + ".json") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(test::read_file(tmp.file(cell + ".json")));
    EXPECT_EQ(j["cell"], cell);
    const std::size_t groups = cell == "cube" ? 8u : cell == "kuhn" ? 10u : 4u;
    EXPECT_EQ(j["edge_groups"]["histogram"].size(), groups);
    EXPECT_EQ(j["topology"]["boundary_edges"].get<long>(), 0);
    EXPECT_EQ(j["topology"]["euler_characteristic"].get<long>(), 2);
    if (cell != "cube") {
      EXPECT_NE(r.out.find("edge groups (" + cell + " 0-"), std::string::npos) << r.out;
    }
  }
  const auto bad = test::run_cli("extract '" + raw + "' -o '" + tmp.file("x.ply") + "' --iso 0 --cell tetra");
  EXPECT_EQ(bad.exit_code, 2);
  const auto macet = test::run_cli("extract '" + raw + "' -o '" + tmp.file("x.ply") + "' --iso 0 --cell kuhn --macet projection");
  EXPECT_EQ(macet.exit_code, 2);
  EXPECT_NE(macet.err.find("Macet"), std::string::npos) << macet.err;
  const auto help = test::run_cli("extract --help");
  EXPECT_NE(help.out.find("--cell"), std::string::npos);
}

}  // namespace
}  // namespace eg
