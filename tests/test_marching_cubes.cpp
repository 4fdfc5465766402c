// The kernel: every case on a single cell, closed analytic surfaces, determinism,
// orientation, exact isovalue hits, NaNs, world coordinates.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>

#include <bitset>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/cube.h"
#include "engine/edge_groups.h"
#include "engine/marching_cubes.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::sphere_field;

// Every kernel property holds for every case table.
class EveryTable : public ::testing::TestWithParam<Table> {
 protected:
  const CaseTable& table() const { return case_table(GetParam()); }
  MarchingCubesParams params(double iso = 0.0) const {
    MarchingCubesParams p;
    p.table = &table();
    p.isovalue = iso;
    p.face_groups = true;
    return p;
  }
};
INSTANTIATE_TEST_SUITE_P(Tables, EveryTable, ::testing::Values(Table::Classic, Table::EdgeGroup, Table::Dynamic),
                         [](const auto& info) { return std::string(table_name(info.param)); });
using test::torus_field;
using test::view_of;

// A 2x2x2 volume realising case c: corner i is 0 (below 0.5) when bit i is set, else 1.
std::vector<float> single_cell(int c) {
  std::vector<float> v(8);
  for (int i = 0; i < 8; ++i) {
    const auto& p = cube::kCorner[i];
    v[p[0] + 2 * (p[1] + 2 * p[2])] = (c >> i) & 1 ? 0.0f : 1.0f;
  }
  return v;
}

std::array<double, 3> vertex(const Mesh& m, std::uint32_t i) {
  return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
}

std::array<double, 3> sub(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
std::array<double, 3> cross(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const std::array<double, 3>& a, const std::array<double, 3>& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
std::array<double, 3> triangle_normal(const Mesh& m, std::size_t t) {
  const auto a = vertex(m, m.triangles[3 * t]), b = vertex(m, m.triangles[3 * t + 1]), c = vertex(m, m.triangles[3 * t + 2]);
  return cross(sub(b, a), sub(c, a));
}
std::array<double, 3> centroid(const Mesh& m, std::size_t t) {
  std::array<double, 3> c{0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const auto p = vertex(m, m.triangles[3 * t + k]);
    for (int a = 0; a < 3; ++a) c[a] += p[a] / 3;
  }
  return c;
}

// The cube edge a vertex of a single-cell mesh lies on (it is strictly inside one edge).
int edge_of(const std::array<double, 3>& p) {
  for (int e = 0; e < 12; ++e) {
    const auto& o = cube::kEdgeOrigin[e];
    const int axis = cube::kEdgeAxis[e];
    bool on = true;
    for (int a = 0; a < 3; ++a)
      if (a != axis && std::abs(p[a] - o[a]) > 1e-6) on = false;
    if (on && p[axis] > 0 && p[axis] < 1) return e;
  }
  return -1;
}

TEST_P(EveryTable, EveryCaseMatchesItsActiveEdgesAndTable) {
  const CaseTable& table = this->table();
  for (int c = 0; c < 256; ++c) {
    SCOPED_TRACE("case " + std::to_string(c));
    const auto v = single_cell(c);
    const Mesh m = marching_cubes(view_of(v, {2, 2, 2}), params(0.5));
    const std::uint16_t active = cube::active_edges(c);
    EXPECT_EQ(m.vertex_count(), std::bitset<12>(active).count());
    EXPECT_EQ(m.triangle_count(), table.triangle_count[c]);
    std::uint16_t used = 0;
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      std::uint16_t tri = 0;
      for (int k = 0; k < 3; ++k) {
        const int e = edge_of(vertex(m, m.triangles[3 * t + k]));
        ASSERT_GE(e, 0);
        EXPECT_TRUE(active >> e & 1) << "triangle uses inactive edge " << e;
        tri |= std::uint16_t(1u << e);
      }
      EXPECT_EQ(std::bitset<12>(tri).count(), 3u) << "triangle repeats an edge";
      int e[3], k = 0;
      for (int b = 0; b < 12; ++b)
        if (tri >> b & 1) e[k++] = b;
      EXPECT_EQ(m.face_groups[t], edge_group(e[0], e[1], e[2]));
      for (int f = 0; f < 6; ++f) EXPECT_NE(tri & cube::face_edges(f), tri) << "triangle lies in face " << f;
      used |= tri;
    }
    EXPECT_EQ(used, active) << "an active edge has no triangle";
  }
}

// The table's triangles on a cube face depend only on that face's four corners, and the
// two faces glued by a translation agree: neighbouring cells meet without cracks.
TEST_P(EveryTable, FaceSegmentsDependOnlyOnTheFace) {
  const CaseTable& table = this->table();
  for (int axis = 0; axis < 3; ++axis) {
    // Corners on the low and high face of this axis, matched by translation.
    std::vector<int> low, high;
    for (int i = 0; i < 8; ++i)
      if (cube::kCorner[i][axis] == 0) low.push_back(i);
    for (int i : low)
      for (int j = 0; j < 8; ++j) {
        auto q = cube::kCorner[i];
        q[axis] = 1;
        if (cube::kCorner[j] == q) high.push_back(j);
      }
    // Edge lying in a face, by its position relative to that face (axis coordinate dropped).
    auto face_key = [&](int e) {
      auto o = cube::kEdgeOrigin[e];
      o[axis] = 0;
      return std::make_pair(o, cube::kEdgeAxis[e]);
    };
    std::map<int, std::set<std::pair<std::pair<std::array<int, 3>, int>, std::pair<std::array<int, 3>, int>>>> seen;
    for (int side = 0; side < 2; ++side) {
      const std::vector<int>& corners = side ? high : low;
      for (int c = 0; c < 256; ++c) {
        int pattern = 0;
        for (std::size_t k = 0; k < 4; ++k) pattern |= ((c >> corners[k]) & 1) << k;
        std::set<std::pair<std::pair<std::array<int, 3>, int>, std::pair<std::array<int, 3>, int>>> segs;
        for (int t = 0; t < table.triangle_count[c]; ++t)
          for (int k = 0; k < 3; ++k) {
            const int a = table.triangles[c][3 * t + k], b = table.triangles[c][3 * t + (k + 1) % 3];
            auto in_face = [&](int e) {
              const int end0 = cube::kEdgeCorners[e][0], end1 = cube::kEdgeCorners[e][1];
              return cube::kCorner[end0][axis] == side && cube::kCorner[end1][axis] == side;
            };
            if (in_face(a) && in_face(b)) segs.insert(std::minmax(face_key(a), face_key(b)));
          }
        auto [it, inserted] = seen.emplace(pattern, segs);
        EXPECT_EQ(it->second, segs) << "axis " << axis << " pattern " << pattern << " case " << c;
      }
    }
  }
}

TEST_P(EveryTable, TrianglesFaceAwayFromTheGradient) {
  // For one cell, -grad f points from the above corners toward the below corners.
  for (int c = 1; c < 255; ++c) {
    const auto v = single_cell(c);
    const Mesh m = marching_cubes(view_of(v, {2, 2, 2}), params(0.5));
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      // Trilinear gradient at the triangle's centroid.
      const auto q = centroid(m, t);
      std::array<double, 3> g{0, 0, 0};
      for (int i = 0; i < 8; ++i) {
        const auto& k = cube::kCorner[i];
        const double f = (c >> i) & 1 ? 0.0 : 1.0;
        for (int a = 0; a < 3; ++a) {
          double w = 1;
          for (int b = 0; b < 3; ++b)
            if (b != a) w *= k[b] ? q[b] : 1 - q[b];
          g[a] += f * w * (k[a] ? 1 : -1);
        }
      }
      EXPECT_LT(dot(triangle_normal(m, t), g), 0) << "case " << c << " triangle " << t;
    }
  }
}

QualityReport sphere_report(const Mesh& m) { return measure_quality(m); }

TEST_P(EveryTable, SphereIsWatertightGenusZeroAndOnTheSurface) {
  const Dims dims{64, 64, 64};
  const Vec3 c{31.7, 32.3, 31.9};
  const double r = 24.0;
  const auto f = sphere_field(dims, c, r);
  const Mesh m = marching_cubes(view_of(f, dims), params());
  const QualityReport q = sphere_report(m);
  EXPECT_GT(m.triangle_count(), 10000u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.euler_characteristic, 2);
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    const double d = std::sqrt(dot(sub(vertex(m, std::uint32_t(i)), c), sub(vertex(m, std::uint32_t(i)), c)));
    ASSERT_NEAR(d, r, 0.01 * r);
  }
  // f grows outward, so -grad f and every triangle normal point inward.
  for (std::size_t t = 0; t < m.triangle_count(); ++t) ASSERT_LT(dot(triangle_normal(m, t), sub(centroid(m, t), c)), 0);
}

TEST(Sphere, BrightObjectFacesOutward) {
  const Dims dims{40, 40, 40};
  const Vec3 c{19.5, 20.25, 19.75};
  auto f = sphere_field(dims, c, 14.0);
  for (float& x : f) x = -x;  // high inside, like bone in CT
  MarchingCubesParams p;
  const Mesh m = marching_cubes(view_of(f, dims), p);
  ASSERT_GT(m.triangle_count(), 0u);
  for (std::size_t t = 0; t < m.triangle_count(); ++t) ASSERT_GT(dot(triangle_normal(m, t), sub(centroid(m, t), c)), 0);
}

TEST_P(EveryTable, TorusIsWatertightGenusOne) {
  const Dims dims{72, 72, 40};
  const auto f = torus_field(dims, {35.6, 36.2, 19.7}, 22.0, 8.0);
  const Mesh m = marching_cubes(view_of(f, dims), params());
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.euler_characteristic, 0);
}

TEST_P(EveryTable, RandomFieldIsCrackFreeEverywhereInside) {
  // On noise every table case occurs; interior mesh edges must have exactly two
  // triangles, and only edges on the volume's faces may be boundary.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const Dims dims{17, 13, 11};
  std::vector<float> f(std::size_t(dims[0] * dims[1] * dims[2]));
  for (float& x : f) x = u(rng);
  const Mesh m = marching_cubes(view_of(f, dims), params(0.5));
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (std::size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = m.triangles[3 * t + k], b = m.triangles[3 * t + (k + 1) % 3];
      ++uses[std::minmax(a, b)];
    }
  auto on_volume_face = [&](std::uint32_t v) {
    const auto p3 = vertex(m, v);
    for (int a = 0; a < 3; ++a)
      if (p3[a] == 0 || p3[a] == double(dims[a] - 1)) return true;
    return false;
  };
  int boundary = 0;
  for (const auto& [edge, n] : uses) {
    EXPECT_LE(n, 2);
    if (n == 1) {
      ++boundary;
      EXPECT_TRUE(on_volume_face(edge.first) && on_volume_face(edge.second));
    }
  }
  EXPECT_GT(boundary, 0);
  EXPECT_EQ(measure_quality(m).duplicate_vertices, 0u);
}

TEST_P(EveryTable, SameArraysForAnyThreadCount) {
  const Dims dims{61, 47, 53};
  const auto f = test::wavy_field(dims);
  std::vector<Mesh> meshes;
  for (int threads : {1, 2, 8}) {
    MarchingCubesParams p = params();
    p.normals = true;
    tbb::task_arena arena(threads);  // the kernel runs in its caller's arena
    meshes.push_back(arena.execute([&] { return marching_cubes(view_of(f, dims), p); }));
  }
  ASSERT_GT(meshes[0].triangle_count(), 1000u);
  for (std::size_t i = 1; i < meshes.size(); ++i) EXPECT_TRUE(test::identical(meshes[i], meshes[0])) << i;
}

TEST_P(EveryTable, SamplesOnTheIsovalueMakeNoHolesNorDuplicates) {
  // Integer distances: thousands of samples equal the isovalue exactly.
  const Dims dims{30, 30, 30};
  const auto f = test::rounded_distance_field(dims, {14.5, 15.0, 14.0});
  ASSERT_GT(std::count(f.begin(), f.end(), std::uint8_t(10)), 100);
  const MarchingCubesParams p = params(10.0);
  const Mesh m = marching_cubes(VolumeView{f.data(), dims, VoxelType::UInt8}, p);
  const QualityReport q = measure_quality(m);
  EXPECT_GT(m.triangle_count(), 500u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.degenerate, 0u);
  EXPECT_EQ(q.euler_characteristic, 2);
  // The rule: a sample equal to the isovalue counts as above, so vertices stay near it
  // but never on it.
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const auto p3 = vertex(m, std::uint32_t(v));
    const bool on_grid = p3[0] == std::round(p3[0]) && p3[1] == std::round(p3[1]) && p3[2] == std::round(p3[2]);
    ASSERT_FALSE(on_grid);
  }
}

TEST(NaN, CellsTouchingNaNEmitNothingAndNoVertexIsLeftOver) {
  const Dims dims{32, 32, 32};
  auto f = sphere_field(dims, {15.6, 16.1, 15.8}, 10.0);
  const Mesh clean = marching_cubes(view_of(f, dims), MarchingCubesParams{});
  // Put a NaN on a sample right next to the surface.
  const std::size_t hole = std::size_t(26 + 32 * (16 + 32 * 16));
  ASSERT_LT(std::abs(f[hole]), 1.0f);
  f[hole] = std::nanf("");
  const Mesh m = marching_cubes(view_of(f, dims), MarchingCubesParams{});
  EXPECT_LT(m.triangle_count(), clean.triangle_count());
  // The eight cells around the NaN sample are gone; nothing else changes.
  for (float c : m.positions) ASSERT_TRUE(std::isfinite(c));
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.unreferenced_vertices, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_GT(q.boundary_edges, 0u);  // the hole the NaN cells leave
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const auto c = centroid(m, t);
    EXPECT_FALSE(std::abs(c[0] - 26) < 1 && std::abs(c[1] - 16) < 1 && std::abs(c[2] - 16) < 1);
  }
}

TEST(WorldCoordinates, SpacingAndOriginApply) {
  const Dims dims{24, 20, 18};
  const auto f = sphere_field(dims, {11.3, 9.7, 8.6}, 6.0);
  const Mesh unit = marching_cubes(view_of(f, dims), MarchingCubesParams{});
  const Vec3 s{0.5, 2.0, 1.4}, o{-10.0, 3.0, 100.0};
  const Mesh world = marching_cubes(view_of(f, dims, s, o), MarchingCubesParams{});
  ASSERT_EQ(unit.positions.size(), world.positions.size());
  EXPECT_TRUE(unit.triangles == world.triangles);
  for (std::size_t i = 0; i < unit.positions.size(); ++i)
    ASSERT_NEAR(world.positions[i], o[i % 3] + s[i % 3] * unit.positions[i], 1e-4);
}

TEST(Normals, UnitLengthAndAgreeWithWinding) {
  const Dims dims{40, 40, 40};
  const auto f = sphere_field(dims, {19.6, 20.2, 19.9}, 13.0);
  MarchingCubesParams p;
  p.normals = true;
  const Mesh m = marching_cubes(view_of(f, dims, {1.0, 1.5, 0.75}), p);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const std::array<double, 3> n{m.normals[3 * v], m.normals[3 * v + 1], m.normals[3 * v + 2]};
    ASSERT_NEAR(dot(n, n), 1.0, 1e-5);
  }
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const std::uint32_t v = m.triangles[3 * t];
    const std::array<double, 3> n{m.normals[3 * v], m.normals[3 * v + 1], m.normals[3 * v + 2]};
    ASSERT_GT(dot(n, triangle_normal(m, t)), 0);
  }
}

TEST(Degenerate, ConstantAndFlatVolumesGiveEmptyMeshes) {
  std::vector<float> f(5 * 6 * 7, 3.0f);
  MarchingCubesParams p;
  p.isovalue = 3.0;
  EXPECT_EQ(marching_cubes(view_of(f, {5, 6, 7}), p).triangle_count(), 0u);
  std::vector<float> slab(5 * 6 * 1, 1.0f);
  EXPECT_EQ(marching_cubes(view_of(slab, {5, 6, 1}), p).triangle_count(), 0u);
}

TEST(Progress, ReportsAndCancels) {
  const Dims dims{64, 64, 64};
  const auto f = sphere_field(dims, {31.5, 31.5, 31.5}, 20.0);
  double last = -1;
  MarchingCubesParams p;
  p.progress = [&](double x) {
    EXPECT_GE(x, last);
    last = x;
    return true;
  };
  marching_cubes(view_of(f, dims), p);
  EXPECT_EQ(last, 1.0);
  p.progress = [](double) { return false; };
  try {
    marching_cubes(view_of(f, dims), p);
    FAIL() << "expected cancellation";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
  }
}

}  // namespace
}  // namespace eg

namespace eg {
namespace {

TEST(DynamicTable, NeverWorseThanTheClassicTableOnAnyCell) {
  // Per polygon the dynamic choice maximises the worst radius ratio among all legal
  // triangulations, the classic one among them: so cell by cell it cannot lose.
  const Dims dims{40, 36, 33};
  const auto f = test::sample_field(dims, [](double x, double y, double z) {
    return float(std::sin(0.41 * x) * std::cos(0.37 * y) + std::sin(0.29 * y + 0.3) * std::cos(0.43 * z) +
                 std::sin(0.31 * z) * std::cos(0.47 * x + 0.1));
  });
  MarchingCubesParams p;
  p.table = &classic_case_table();
  const Mesh classic = marching_cubes(test::view_of(f, dims), p);
  p.table = &dynamic_case_table();
  const Mesh dynamic = marching_cubes(test::view_of(f, dims), p);
  ASSERT_TRUE(classic.positions == dynamic.positions);  // same vertices, other connectivity
  ASSERT_EQ(classic.triangle_count(), dynamic.triangle_count());
  EXPECT_GE(measure_quality(dynamic).min, measure_quality(classic).min);
  EXPECT_FALSE(classic.triangles == dynamic.triangles);
}

}  // namespace
}  // namespace eg
