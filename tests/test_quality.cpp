// Triangle quality and topology measures, and the `quality` command's report.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include "edgegroups/edgegroups.h"
#include "engine/quality.h"
#include "engine/topology.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::HasSubstr;

Mesh make_mesh(std::vector<float> positions, std::vector<std::uint32_t> triangles) {
  Mesh m;
  m.positions.assign(positions.begin(), positions.end());
  m.triangles.assign(triangles.begin(), triangles.end());
  return m;
}

// A unit cube: 8 vertices, 12 outward-wound triangles.
Mesh cube() {
  return make_mesh({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1},
                   {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                    1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7});
}

std::set<std::string> keys(const nlohmann::json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

// ---- radius ratio ------------------------------------------------------------------------------
TEST(RadiusRatio, Equilateral) {
  const Point3d a{0, 0, 0}, b{1, 0, 0}, c{0.5, std::sqrt(3.0) / 2, 0};
  EXPECT_NEAR(radius_ratio(a, b, c), 1.0, 1e-12);
  EXPECT_LE(radius_ratio(a, b, c), 1.0);  // clamped
  const float fa[3] = {0, 0, 5}, fb[3] = {2, 0, 5}, fc[3] = {1, float(std::sqrt(3.0)), 5};
  EXPECT_NEAR(radius_ratio(fa, fb, fc), 1.0, 1e-6);
}

TEST(RadiusRatio, RightIsosceles) {
  // Legs 1, hypotenuse sqrt(2): q = sqrt(2) * sqrt(2) * (2 - sqrt(2)) / sqrt(2) = 2 sqrt(2) - 2.
  EXPECT_NEAR(radius_ratio(Point3d{0, 0, 0}, Point3d{1, 0, 0}, Point3d{0, 1, 0}), 2 * std::sqrt(2.0) - 2, 1e-15);
  const float a[3] = {0, 0, 0}, b[3] = {0, 4, 0}, c[3] = {0, 0, 4};
  EXPECT_NEAR(radius_ratio(a, b, c), 2 * std::sqrt(2.0) - 2, 1e-15);
}

TEST(RadiusRatio, DegenerateIsZero) {
  EXPECT_EQ(radius_ratio(Point3d{0, 0, 0}, Point3d{1, 0, 0}, Point3d{2, 0, 0}), 0.0);  // collinear
  EXPECT_EQ(radius_ratio(Point3d{0, 0, 0}, Point3d{1, 1, 1}, Point3d{0, 0, 0}), 0.0);  // repeated vertex
  EXPECT_EQ(radius_ratio(Point3d{3, 3, 3}, Point3d{3, 3, 3}, Point3d{3, 3, 3}), 0.0);
  EXPECT_EQ(radius_ratio(Point3d{0, 0, 0}, Point3d{NAN, 0, 0}, Point3d{0, 1, 0}), 0.0);
}

TEST(RadiusRatio, HistogramBin) {
  EXPECT_EQ(histogram_bin(0.0), 0);
  EXPECT_EQ(histogram_bin(0.0499), 0);
  EXPECT_EQ(histogram_bin(0.05), 1);
  EXPECT_EQ(histogram_bin(0.999), 19);
  EXPECT_EQ(histogram_bin(1.0), 19);
}

// ---- statistics ----------------------------------------------------------------------------------
TEST(MeasureQuality, EmptyMeshIsAllZero) {
  const QualityReport r = measure_quality(Mesh{});
  EXPECT_EQ(r.triangles, 0u);
  EXPECT_EQ(r.vertices, 0u);
  EXPECT_EQ(r.min, 0.0);
  EXPECT_EQ(r.p01, 0.0);
  EXPECT_EQ(r.mean, 0.0);
  EXPECT_EQ(r.edges, 0u);
  EXPECT_EQ(r.euler_characteristic, 0);
  for (std::size_t n : r.histogram) EXPECT_EQ(n, 0u);
  EXPECT_TRUE(triangle_qualities(Mesh{}).empty());
}

TEST(MeasureQuality, DegenerateTrianglesAreCounted) {
  // An equilateral triangle, a collinear one, one with a repeated vertex, and a very thin
  // but not degenerate one.
  const float h = float(std::sqrt(3.0) / 2);
  const Mesh m = make_mesh({0, 0, 0, 1, 0, 0, 0.5f, h, 0, 2, 0, 0, 0.5f, 1e-3f, 0},
                           {0, 1, 2, 0, 1, 3, 0, 0, 1, 0, 3, 4});
  const std::vector<double> q = triangle_qualities(m);
  ASSERT_EQ(q.size(), 4u);
  EXPECT_NEAR(q[0], 1.0, 1e-6);
  EXPECT_EQ(q[1], 0.0);
  EXPECT_EQ(q[2], 0.0);
  EXPECT_GT(q[3], 0.0);
  const QualityReport r = measure_quality(m);
  EXPECT_EQ(r.degenerate, 2u);
  EXPECT_EQ(r.below_0_1, 3u);
  EXPECT_EQ(r.min, 0.0);
  EXPECT_NEAR(r.mean, (q[0] + q[3]) / 4, 1e-12);
  EXPECT_EQ(r.histogram[0], 3u);
  EXPECT_EQ(r.histogram[19], 1u);
}

TEST(MeasureQuality, PercentileAndHistogramOnAKnownDistribution) {
  // Isosceles triangles of base 2 and growing height: q rises to 1 (at height sqrt 3), then falls.
  std::vector<float> p;
  std::vector<std::uint32_t> t;
  const int n = 1000;
  for (int i = 0; i < n; ++i) {
    const float z = float(i);
    const float height = 0.002f * float(i + 1);  // q from ~0 up to ~1
    const auto base = static_cast<std::uint32_t>(p.size() / 3);
    p.insert(p.end(), {-1, 0, z, 1, 0, z, 0, height, z});
    t.insert(t.end(), {base, base + 1, base + 2});
  }
  const Mesh m = make_mesh(p, t);
  std::vector<double> q = triangle_qualities(m);
  const QualityReport r = measure_quality(m);

  std::array<std::size_t, 20> histogram{};
  double sum = 0;
  for (double v : q) {
    ++histogram[histogram_bin(v)];
    sum += v;
  }
  std::sort(q.begin(), q.end());
  EXPECT_EQ(r.p01, q[9]);  // floor(0.01 * 999)
  EXPECT_EQ(r.min, q[0]);
  EXPECT_NEAR(r.mean, sum / n, 1e-12);
  EXPECT_EQ(r.histogram, histogram);
  EXPECT_EQ(r.below_0_1, std::size_t(std::lower_bound(q.begin(), q.end(), 0.1) - q.begin()));
  EXPECT_EQ(r.degenerate, 0u);
}

TEST(MeasureQuality, PercentileIndexIsFloorOfOnePercent) {
  // k zero-quality triangles among n: p01 is q at index floor(0.01 (n - 1)) of the sorted list.
  auto p01 = [](int degenerate, int good) {
    std::vector<float> p{0, 0, 0, 1, 0, 0, 0.5f, float(std::sqrt(3.0) / 2), 0, 2, 0, 0};
    std::vector<std::uint32_t> t;
    for (int i = 0; i < good; ++i) t.insert(t.end(), {0, 1, 2});
    for (int i = 0; i < degenerate; ++i) t.insert(t.end(), {0, 1, 3});
    return measure_quality(make_mesh(p, t)).p01;
  };
  EXPECT_EQ(p01(1, 99), 0.0);               // n = 100: index 0, the worst
  EXPECT_NEAR(p01(1, 100), 1.0, 1e-6);      // n = 101: index 1, the second worst
  EXPECT_EQ(p01(2, 100), 0.0);              // n = 102: index 1
  EXPECT_NEAR(p01(2, 199), 1.0, 1e-6);      // n = 201: index 2
  EXPECT_NEAR(p01(0, 1), 1.0, 1e-6);
}

// ---- topology -------------------------------------------------------------------------------------
TEST(MeasureQuality, ClosedTetrahedron) {
  const Mesh m = make_mesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2});
  const QualityReport r = measure_quality(m);
  EXPECT_EQ(r.edges, 6u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.euler_characteristic, 2);
  EXPECT_EQ(r.duplicate_vertices, 0u);
  EXPECT_EQ(r.unreferenced_vertices, 0u);
}

TEST(MeasureQuality, ClosedCube) {
  const QualityReport r = measure_quality(cube());
  EXPECT_EQ(r.triangles, 12u);
  EXPECT_EQ(r.vertices, 8u);
  EXPECT_EQ(r.edges, 18u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.euler_characteristic, 2);
  EXPECT_NEAR(r.min, 2 * std::sqrt(2.0) - 2, 1e-12);  // all right isosceles
  EXPECT_NEAR(r.mean, 2 * std::sqrt(2.0) - 2, 1e-12);
  EXPECT_EQ(r.histogram[16], 12u);
}

TEST(MeasureQuality, OpenQuad) {
  const QualityReport r = measure_quality(make_mesh({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(r.edges, 5u);
  EXPECT_EQ(r.boundary_edges, 4u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.euler_characteristic, 1);
}

TEST(MeasureQuality, ThreeTrianglesOnOneEdge) {
  const QualityReport r = measure_quality(
      make_mesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1}, {0, 1, 2, 1, 0, 3, 0, 1, 4}));
  EXPECT_EQ(r.edges, 7u);
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  EXPECT_EQ(r.boundary_edges, 6u);
}

TEST(MeasureQuality, RepeatedVertexTriangleHasNoSelfEdge) {
  const QualityReport r = measure_quality(make_mesh({0, 0, 0, 1, 0, 0}, {0, 0, 1}));
  EXPECT_EQ(r.edges, 1u);           // 0-1, used twice by the same triangle
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.degenerate, 1u);
}

TEST(MeasureQuality, DuplicateAndUnreferencedVertices) {
  // Vertices 3 and 5 repeat vertex 0 (one at -0), vertex 4 repeats 1; vertex 6 is unused.
  const Mesh m = make_mesh({0, 0, 0, 1, 0, 0, 0, 1, 0, -0.0f, 0, 0, 1, 0, 0, 0, 0, -0.0f, 7, 7, 7},
                           {0, 1, 2, 3, 4, 2, 5, 1, 2});
  const QualityReport r = measure_quality(m);
  EXPECT_EQ(r.duplicate_vertices, 3u);
  EXPECT_EQ(r.unreferenced_vertices, 1u);
}

TEST(MeasureQuality, ManyVerticesAtOnePlace) {
  // A bucket holding every vertex must stay fast (sorted, not compared pairwise).
  Mesh m;
  m.positions.assign(3 * 200000, 1.5f);
  const QualityReport r = measure_quality(m);
  EXPECT_EQ(r.duplicate_vertices, 199999u);
  EXPECT_EQ(r.unreferenced_vertices, 200000u);
}

TEST(MeasureQuality, LargeClosedMeshMatchesFormulas) {
  // A torus grid of n x n quads: V = n^2, E = 3 n^2, F = 2 n^2, chi = 0, closed. Large
  // enough that the edges are grouped in more than one round.
  const int n = 900;
  Mesh m;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / n;
      m.positions.insert(m.positions.end(), {float((3 + std::cos(v)) * std::cos(u)), float((3 + std::cos(v)) * std::sin(u)),
                                             float(std::sin(v))});
    }
  const auto id = [n](int i, int j) { return static_cast<std::uint32_t>((j % n) * n + (i % n)); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  const QualityReport r = measure_quality(m);
  EXPECT_EQ(r.edges, 3u * n * n);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.euler_characteristic, 0);
  EXPECT_EQ(r.duplicate_vertices, 0u);
  EXPECT_EQ(r.degenerate, 0u);
  EXPECT_GT(r.min, 0.1);
}

TEST(FirstAtSamePosition, SmallCases) {
  const std::vector<float> p{1, 2, 3, 0, 0, 0, 1, 2, 3, -0.0f, 0, 0, 1, 2, 3.0000002f, 0, -0.0f, 0};
  const Buffer<std::uint32_t> first = first_at_same_position(p.data(), p.size() / 3);
  EXPECT_THAT(first, ::testing::ElementsAre(0, 1, 0, 1, 4, 1));
  EXPECT_TRUE(first_at_same_position(nullptr, 0).empty());
}

TEST(FirstAtSamePosition, MatchesASortOnManyPoints) {
  // 2.5M points drawn from 40k positions: several rounds of grouping, big buckets.
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> pick(0, 39999);
  const std::size_t n = 2500000;
  std::vector<float> p(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = pick(rng);
    p[3 * i] = float(k % 200) * 0.5f;
    p[3 * i + 1] = float(k / 200);
    p[3 * i + 2] = 1e-3f;
  }
  const Buffer<std::uint32_t> first = first_at_same_position(p.data(), n);
  std::vector<std::int64_t> first_of(40000, -1);
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int k = int(p[3 * i] * 2) + 200 * int(p[3 * i + 1]);
    if (first_of[k] < 0) first_of[k] = std::int64_t(i);
    mismatches += first[i] != std::uint32_t(first_of[k]);
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(MeasureQuality, ResultsDoNotDependOnThreadCount) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> coord(-1, 1);
  std::uniform_int_distribution<std::uint32_t> vertex(0, 49999);
  Mesh m;
  for (int i = 0; i < 3 * 50000; ++i) m.positions.push_back(coord(rng));
  for (int i = 0; i < 3 * 200000; ++i) m.triangles.push_back(vertex(rng));
  const QualityReport all = measure_quality(m);
  QualityReport one;
  tbb::task_arena(1).execute([&] { one = measure_quality(m); });
  EXPECT_EQ(all.mean, one.mean);  // bitwise: the reduction order is fixed
  EXPECT_EQ(all.min, one.min);
  EXPECT_EQ(all.p01, one.p01);
  EXPECT_EQ(all.histogram, one.histogram);
  EXPECT_EQ(all.edges, one.edges);
  EXPECT_EQ(all.boundary_edges, one.boundary_edges);
  EXPECT_EQ(all.nonmanifold_edges, one.nonmanifold_edges);
}

TEST(MeasureQuality, InvalidIndexIsAnError) {
  Mesh m = cube();
  m.triangles[7] = 8;
  try {
    measure_quality(m);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_THAT(e.what(), HasSubstr("vertex 8"));
  }
}

// ---- the quality command ----------------------------------------------------------------------------
TEST(QualityCli, JsonHasExactlyTheContractKeys) {
  test::TempDir dir;
  write_mesh(dir.file("cube.ply"), cube());
  const test::CliResult r = test::run_cli("quality --json '" + dir.file("cube.ply") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(keys(j), (std::set<std::string>{"triangles", "vertices", "quality", "topology"}));
  EXPECT_EQ(keys(j["quality"]), (std::set<std::string>{"min", "p01", "mean", "below_0_1", "degenerate", "histogram"}));
  EXPECT_EQ(keys(j["topology"]), (std::set<std::string>{"boundary_edges", "nonmanifold_edges", "duplicate_vertices",
                                                        "edges", "euler_characteristic", "unreferenced_vertices"}));
  EXPECT_EQ(j["triangles"], 12);
  EXPECT_EQ(j["vertices"], 8);
  EXPECT_NEAR(j["quality"]["min"].get<double>(), 2 * std::sqrt(2.0) - 2, 1e-12);
  ASSERT_EQ(j["quality"]["histogram"].size(), 20u);
  EXPECT_EQ(j["quality"]["histogram"][16], 12);
  EXPECT_EQ(j["topology"]["boundary_edges"], 0);
  EXPECT_EQ(j["topology"]["euler_characteristic"], 2);
  EXPECT_THAT(r.out, HasSubstr("\n  \"quality\": {\n    \""));  // pretty, 2-space indent
}

TEST(QualityCli, TextReport) {
  test::TempDir dir;
  write_mesh(dir.file("cube.stl"), cube());
  test::CliResult r = test::run_cli("quality '" + dir.file("cube.stl") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("12 triangles, 8 vertices"));
  EXPECT_THAT(r.out, HasSubstr("min 0.8284"));
  EXPECT_THAT(r.out, HasSubstr("0.80-0.85 |########################################| 12"));
  EXPECT_THAT(r.out, HasSubstr("watertight: yes"));

  write_mesh(dir.file("quad.obj"), make_mesh({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3}));
  r = test::run_cli("quality '" + dir.file("quad.obj") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("boundary edges 4"));
  EXPECT_THAT(r.out, HasSubstr("watertight: no"));
}

TEST(QualityCli, BadFilesGiveOneLineAndExitCode2) {
  test::TempDir dir;
  test::CliResult r = test::run_cli("quality '" + dir.file("none.ply") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "edgegroups: cannot read " + dir.file("none.ply") + ": no such file\n");
  EXPECT_EQ(r.out, "");

  test::write_file(dir.file("bad.obj"), "v 1 2\n");
  r = test::run_cli("quality --json '" + dir.file("bad.obj") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "edgegroups: " + dir.file("bad.obj") + ": line 1: vertex needs 3 coordinates\n");

  r = test::run_cli("quality '" + dir.file("x.xyz") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown mesh format '.xyz'"));
}

TEST(QualityCli, HelpExplainsTheReport) {
  const test::CliResult r = test::run_cli("quality --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("--json"));
  EXPECT_THAT(r.out, HasSubstr("radius ratio"));
  EXPECT_THAT(r.out, HasSubstr("q < 0.1"));
  EXPECT_THAT(r.out, HasSubstr("1e-12"));
}

}  // namespace
}  // namespace eg
