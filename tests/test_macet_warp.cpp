// Macet as a grid-point warp (engine/macet_warp.h): the port against the Python reference
// it was found with (Silicium vertices and worst triangles), plain MC's connectivity,
// the kernel's rows against the scalar rule, thread counts, and the point rule itself.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "engine/grid_keys.h"
#include "engine/macet_warp.h"
#include "engine/marching_cubes.h"
#include "engine/sample_field.h"
#include "engine/vertex_placement.h"
#include "support/test_support.h"

namespace eg {
namespace {

const std::string kDemo = std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz";
constexpr double kDemoIso = 140.5;

ExtractOptions warp_options(double iso, Table table, double displace) {
  ExtractOptions o = ExtractOptions::plain(iso);
  o.macet = Macet::Warp;
  o.table = table;
  o.displace = displace;
  return o;
}

// The kernel's mesh with each vertex's grid edge.
struct KeyedMesh {
  Mesh mesh;
  Buffer<std::uint64_t> edges;
};
KeyedMesh keyed_extract(const VolumeView& v, const ExtractOptions& o) {
  KeyedMesh k;
  MarchingCubesParams p = plan_extraction(o).cubes;
  p.vertex_edges = &k.edges;
  k.mesh = marching_cubes(v, p);
  return k;
}

// Edges of the Python reference (research: macet_warp.py, reference_silicium.txt) on
// Silicium at 140.5, no gain: lower end, axis, and the vertex it computed in double.
struct ReferenceEdge {
  int x, y, z, axis;
  double vertex[3];
};
const ReferenceEdge kReference[] = {
    {21, 7, 15, 0, {21.534825535, 6.977724211, 14.942082947}},   // only the upper end moves
    {24, 4, 7, 0, {24.542540610, 4.016693607, 6.966308522}},     // both move
    {50, 29, 5, 0, {50.228490124, 29.000000000, 4.949784973}},   // the lower end moves
    {68, 23, 9, 0, {68.216093946, 23.072048212, 9.000000000}},
    {38, 3, 32, 1, {37.993008291, 3.606482814, 32.054052490}},
    {47, 22, 7, 1, {47.000000000, 22.403846154, 7.000000000}},   // neither moves: the plain cut
    {60, 1, 15, 1, {60.007085299, 1.751388659, 14.991948524}},
    {71, 15, 32, 1, {71.005079490, 15.499522244, 31.958383385}},  // on the grid's last z layer
    {53, 15, 18, 2, {53.005090687, 14.988212616, 18.400224292}},
    {61, 4, 15, 2, {61.051905650, 3.990018144, 15.228899345}},
    {71, 13, 23, 2, {71.000000000, 13.000000000, 23.445652174}},
    {51, 32, 24, 2, {51.006545954, 31.993036002, 24.501654698}},
};

TEST(MacetWarp, SiliciumVerticesAreThePythonReferences) {
  const Volume demo = read_volume(kDemo);
  const KeyedMesh k = keyed_extract(demo.view(), warp_options(kDemoIso, Table::Classic, 0.0));
  std::map<std::uint64_t, std::size_t> vertex_of;
  for (std::size_t i = 0; i < k.edges.size(); ++i) vertex_of[k.edges[i]] = i;
  for (const ReferenceEdge& r : kReference) {
    const auto it = vertex_of.find(edge_key(demo.dims, r.x, r.y, r.z, r.axis));
    ASSERT_NE(it, vertex_of.end()) << r.x << " " << r.y << " " << r.z << " " << r.axis;
    for (int a = 0; a < 3; ++a)  // placed in float here (uint8 samples), in double there
      EXPECT_NEAR(k.mesh.positions[3 * it->second + a], r.vertex[a], 2e-5) << r.x << " " << r.y << " " << r.z << " " << a;
  }
}

TEST(MacetWarp, SiliciumWorstTrianglesAreThePythonReferences) {
  // The reference's worst radius ratio per Table 2 column (classic / modified table,
  // without and with the gain), all above the paper's 0.199 / 0.260 / 0.339 / 0.345.
  struct Column {
    Table table;
    double displace, worst;
  };
  const Column columns[] = {{Table::Classic, 0.0, 0.276269902},
                            {Table::Classic, 0.3, 0.324466716},
                            {Table::EdgeGroup, 0.0, 0.342083808},
                            {Table::EdgeGroup, 0.3, 0.372967337}};
  const Volume demo = read_volume(kDemo);
  for (const Column& c : columns) {
    SCOPED_TRACE(std::string(table_name(c.table)) + " " + std::to_string(c.displace));
    const Mesh m = extract(demo.view(), warp_options(kDemoIso, c.table, c.displace));
    EXPECT_EQ(m.triangle_count(), 32280u);
    EXPECT_NEAR(measure_quality(m).min, c.worst, 1e-4);
  }
}

TEST(MacetWarp, ConnectivityIsPlainMarchingCubes) {
  // No grid point changes side, so a fixed table gives plain MC's triangles, index for
  // index; only the positions differ, by less than a cell.
  const Dims dims{40, 37, 33};
  const auto f = test::wavy_field(dims);
  const VolumeView v = test::view_of(f, dims, {1.0, 0.8, 1.3});
  for (Table table : {Table::Classic, Table::EdgeGroup})
    for (double displace : {0.0, 0.3}) {
      SCOPED_TRACE(std::string(table_name(table)) + " " + std::to_string(displace));
      ExtractOptions plain = ExtractOptions::plain(0.1);
      plain.table = table;
      ExtractStats stats;
      const Mesh a = extract(v, plain), b = extract(v, warp_options(0.1, table, displace), &stats);
      ASSERT_GT(a.triangle_count(), 1000u);
      EXPECT_EQ(a.triangles, b.triangles);
      EXPECT_GT(stats.vertices_moved, b.vertex_count() / 4);
      EXPECT_LT(stats.max_displacement, 1.0);
      EXPECT_GT(measure_quality(b).min, 5 * measure_quality(a).min);
    }
}

TEST(MacetWarp, KernelRowsGiveTheScalarRuleBitForBit) {
  // The kernel computes each point's warp once per row and places edges in batches;
  // place_vertex computes one edge from the field. Same bits for every vertex, in
  // float (uint8 samples) and in double (float64), with the gain and the normals.
  const Volume demo = read_volume(kDemo);
  std::vector<double> wide(demo.bytes.begin(), demo.bytes.end());
  const VolumeView views[] = {demo.view(), VolumeView{wide.data(), demo.dims, VoxelType::Float64, {1.0, 1.1, 0.9}, {2, -1, 0}}};
  for (const VolumeView& v : views) {
    SCOPED_TRACE(voxel_type_name(v.type));
    ExtractOptions o = warp_options(kDemoIso, Table::Classic, 0.3);
    o.normals = true;
    const KeyedMesh k = keyed_extract(v, o);
    const CutPolicy cut = plan_extraction(o).cubes.cut;
    const std::unique_ptr<SampleField> samples = view_sample_field(v);
    const SampleField& field = *samples;
    ExtractStats ignored;
    std::size_t moved = 0;
    for (std::size_t i = 0; i < k.edges.size(); ++i) {
      const GridEdge e = decode_edge(k.edges[i], v.dims);
      PlacedVertex p;
      if (places_in_float(v.type))
        p = place_vertex(field, e.p, e.axis, kDemoIso, PlacementRule<float>(cut), true, false, ignored);
      else
        p = place_vertex(field, e.p, e.axis, kDemoIso, PlacementRule<double>(cut), true, false, ignored);
      for (int a = 0; a < 3; ++a) {
        ASSERT_EQ(k.mesh.positions[3 * i + a], float(p.position[a])) << i << " " << a;
        ASSERT_EQ(k.mesh.normals[3 * i + a], float(p.normal[a])) << i << " " << a;
      }
      moved += (e.axis != 0 && k.mesh.positions[3 * i] != float(v.origin[0] + double(e.p[0]) * v.spacing[0]));
    }
    EXPECT_GT(moved, k.edges.size() / 10);  // off-axis moves happened
  }
}

TEST(MacetWarp, SameArraysForAnyThreadCount) {
  const Dims dims{61, 47, 53};
  const auto f = test::wavy_field(dims);
  ExtractOptions o = warp_options(0.1, Table::Dynamic, 0.3);
  o.normals = true;
  std::vector<Mesh> meshes;
  for (int threads : {1, 2, 8}) {
    o.threads = threads;
    meshes.push_back(extract(test::view_of(f, dims), o));
  }
  ASSERT_GT(meshes[0].triangle_count(), 1000u);
  for (std::size_t i = 1; i < meshes.size(); ++i) EXPECT_TRUE(test::identical(meshes[i], meshes[0])) << i;
}

// The point rule on hand-made neighbourhoods (unit spacing, iso 0, D = 0.4, F = 0.5).
WarpPoint<double> point(double v, const double (&n)[6], const double (&g)[3], const double (&lo)[3] = {-1e9, -1e9, -1e9},
                        const double (&hi)[3] = {1e9, 1e9, 1e9}) {
  CutPolicy cut;
  cut.strength = 0.5;
  cut.warp_distance = 0.4;
  const double h[3] = {1, 1, 1};
  return warp_point(v, n, g, h, lo, hi, warp_constants<double>(cut, {1, 1, 1}, 0.0));
}

TEST(MacetWarp, PointRuleMovesNearPointsAwayOnce) {
  // f = 10 x at x = 0.1: first-order distance 0.01... the nearest cut (to x-1, f = -9.9)
  // is at 0.1 / 10 * 1 = 0.01 as well: deficit 0.39, moved 0.195 along +x (its side).
  WarpPoint<double> w = point(0.1, {-9.9, 10.1, 0.1, 0.1, 0.1, 0.1}, {10, 0, 0});
  EXPECT_NEAR(w.sigma, 0.39, 1e-12);
  EXPECT_NEAR(w.move[0], 0.195, 1e-12);
  EXPECT_EQ(w.move[1], 0.0);
  EXPECT_EQ(w.gradient_length, 10.0);
  // Below the surface it moves the other way, keeping its side.
  w = point(-0.1, {-10.1, 9.9, -0.1, -0.1, -0.1, -0.1}, {10, 0, 0});
  EXPECT_NEAR(w.move[0], -0.195, 1e-12);
  // Far from the surface (0.5 > D) it stays; so does a point without a gradient.
  EXPECT_EQ(point(5, {0, 10, 5, 5, 5, 5}, {5, 0, 0}).sigma, 0.0);
  EXPECT_EQ(point(0.1, {-0.1, 0.1, 0.1, 0.1, 0.1, 0.1}, {0, 0, 0}).sigma, 0.0);
  // A cut nearer than the first-order distance triggers it: |f| / |g| = 1, but the
  // edge to y+ (f = -3) is cut at 0.25.
  w = point(1, {1, 1, 1, -3, 1, 1}, {0, 0, 1});
  EXPECT_NEAR(w.sigma, 0.15, 1e-12);
  EXPECT_NEAR(w.move[2], 0.075, 1e-12);
  // A NaN neighbour cuts nothing (the gradient through it is not usable either).
  w = point(0.1, {std::nan(""), 10.1, 0.1, 0.1, 0.1, 0.1}, {std::nan(""), 0, 0});
  EXPECT_EQ(w.sigma, 0.0);
  EXPECT_EQ(w.move[0], 0.0);  // not NaN
  // On the grid's lower x face it may not leave the grid: the move is cut off there,
  // the value offset (sigma) kept.
  w = point(-0.1, {-0.1, 9.9, -0.1, -0.1, -0.1, -0.1}, {10, 0, 0}, {0, -1e9, -1e9});
  EXPECT_EQ(w.move[0], 0.0);
  EXPECT_NEAR(w.sigma, 0.39, 1e-12);
}

TEST(MacetWarp, EdgeCutStaysInsideAndIsSymmetric) {
  // Swapping the ends swaps t and 1 - t: the vertex does not depend on the direction.
  const double t = warp_cut(-2.0, 6.0, 0.0, 1.0, 0.1, 0.3, 7.0, 5.0, 0.25);
  const double back = warp_cut(6.0, -2.0, 0.0, 1.0, 0.3, 0.1, 5.0, 7.0, 0.75);
  EXPECT_NEAR(t, 1 - back, 1e-15);
  EXPECT_NEAR(t, (2 + 0.1 * 8) / (8 + 0.4 * 8), 1e-15);  // G = max(7, 5, 8 / 1)
  // Neither end moved: the plain cut, bit for bit; a sample on the isovalue stays off it.
  EXPECT_EQ(warp_cut(-2.0, 6.0, 0.0, 1.0, 0.0, 0.0, 7.0, 5.0, 0.25), 0.25);
  EXPECT_GE(warp_cut(0.0, 6.0, 0.0, 1.0, 0.0, 0.0, 7.0, 5.0, kCutMargin), kCutMargin);
  EXPECT_GT(warp_cut(0.0, 6.0, 0.0, 1.0, 0.4, 0.0, 7.0, 5.0, kCutMargin), 0.3);
  // Infinite samples: the plain rule's cut.
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(warp_cut(-2.0, inf, 0.0, 1.0, 0.2, 0.0, inf, inf, 1.0 - kCutMargin), 1.0 - kCutMargin);
}

TEST(MacetWarp, NamesAndOptions) {
  EXPECT_EQ(parse_macet("warp"), Macet::Warp);
  EXPECT_STREQ(macet_name(Macet::Warp), "warp");
  ExtractOptions o = warp_options(0.0, Table::Classic, 0.0);
  EXPECT_EQ(plan_extraction(o).cubes.cut.warp_distance, 0.4);
  EXPECT_EQ(placement_halo(plan_extraction(o).cubes.cut, false), 1);
  o.macet_distance = 0.0;
  try {
    plan_extraction(o);
    FAIL() << "a zero warp distance should be refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
  }
  o.macet_distance = 0.4;
  o.cell = Cell::Kuhn;
  EXPECT_THROW(plan_extraction(o), Error);
}

}  // namespace
}  // namespace eg
