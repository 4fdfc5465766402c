// Cut-point policies: the gain function, and every policy with every table keeping
// closed surfaces closed, welded and of the same genus; no NaN anywhere.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <tuple>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"
#include "engine/macet_transform.h"
#include "engine/vertex_placement.h"
#include "support/test_support.h"

namespace eg {
namespace {

TEST(PerlinGain, FixedPointsSymmetryAndDirection) {
  for (double t : {0.0, 0.5, 1.0}) EXPECT_NEAR(perlin_gain(0.3, t), t, 1e-12);
  for (double t = 0.01; t < 1; t += 0.01) {
    EXPECT_NEAR(perlin_gain(0.3, 1 - t), 1 - perlin_gain(0.3, t), 1e-12);
    // g = 0.3 pulls cut points toward the middle of the edge.
    EXPECT_LE(std::abs(perlin_gain(0.3, t) - 0.5), std::abs(t - 0.5) + 1e-12);
  }
  EXPECT_GT(perlin_gain(0.3, 0.1), 0.2);  // the biggest moves are near the ends
  EXPECT_NEAR(perlin_gain(0.5, 0.2), 0.2, 1e-12);  // g = 0.5 is the identity
}

// The gains the sweeps below check: the paper's 0.3, weaker and stronger ones, and 0.5
// (exponent 1: the identity).
constexpr double kSweepGains[] = {0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 0.9};

// The exponent of Perlin's bias, as PlacementRule computes it.
double bias_exponent(double g) { return std::log(1.0 - g) / std::log(0.5); }

TEST(PowUnit, DoubleMatchesStdPow) {
  for (double g : kSweepGains) {
    const double e = bias_exponent(g);
    double worst = 0;
    for (int i = 1; i <= (1 << 16); ++i) {
      const double x = std::ldexp(double(i), -16) * (1 - std::ldexp(1.0, -10)) + std::ldexp(1.0, -10);
      worst = std::max(worst, std::abs(pow_unit(x, e) - std::pow(x, e)) / std::pow(x, e));
    }
    EXPECT_LT(worst, 1e-12 * std::max(1.0, e)) << "g = " << g;  // the rounding of e log2 x grows with e
  }
}

// The error of float r against the exact value v, in ulps of float at v.
double float_ulps(float r, double v) {
  int binary = 0;
  std::frexp(v, &binary);  // v in [2^(binary-1), 2^binary)
  return std::abs(double(r) - v) / std::ldexp(1.0, binary - 1 - 23);
}

// The float pow_unit and fast_gain (the cut parameter of vertices placed in float) against
// std::pow in double, over every t = i 2^-20 in (0, 1) and x = 2t in the part of
// [2^-15, 1] the kernel reaches and below it. The bound is what the method gives (the
// comment of pow_unit): the polynomials' truncation below 0.1 ulp, the rest rounding;
// one term fewer in either polynomial, or the exponent not split, exceeds it. Deterministic
// (no libm in the float path), so the tight bound is stable.
TEST(PowUnit, FloatIsWithinAFewUlpsOfTheExactGain) {
  for (double g : kSweepGains) {
    const double e = bias_exponent(g);
    const SplitExponent split = split_exponent(e);
    EXPECT_NEAR(double(split.hi) + double(split.lo), e, std::ldexp(e, -44)) << "g = " << g;
    double worst_pow = 0, worst_gain = 0;
    for (int i = 1; i < (1 << 20); ++i) {
      const float t = std::ldexp(float(i), -20);
      const float x = std::max(2.0f * t, 0x1p-15f);
      if (x <= 1.0f) worst_pow = std::max(worst_pow, float_ulps(pow_unit(x, split), std::pow(double(x), e)));
      if (t >= float(kCutMargin) && t <= float(1 - kCutMargin))  // the kernel's cut parameters
        worst_gain = std::max(worst_gain, float_ulps(fast_gain(split, t), perlin_gain(g, double(t))));
    }
    std::printf("g = %.2f: pow_unit %.3f ulps, fast_gain %.3f ulps\n", g, worst_pow, worst_gain);
    // 1.6 ulps to e = 1 (g = 0.5), measured 1.55 at g = 0.4; beyond, the rounding of
    // log2 m is scaled by e. Degree 6 for 2^f gives 2.9 ulps here, log2 m through u^7/7
    // 1.67 (at g = 0.3), no split of e 2.9.
    const double bound = 1.6 * std::max(1.0, e);
    EXPECT_LE(worst_pow, bound) << "g = " << g;
    EXPECT_LE(worst_gain, bound) << "g = " << g;
  }
}

// Both precisions of the gained cut keep Perlin's fixed points and symmetry.
TEST(PowUnit, FloatGainKeepsTheMiddleAndTheMargins) {
  const PlacementRule<float> rule([] {
    CutPolicy c;
    c.gain = 0.3;
    return c;
  }());
  EXPECT_EQ(gained_cut(rule.gain_power(), 0.5f), 0.5f);
  EXPECT_EQ(gained_cut(rule.gain_power(), 0.0f), float(kCutMargin));
  EXPECT_EQ(gained_cut(rule.gain_power(), 1.0f), float(1 - kCutMargin));
  EXPECT_EQ(cut_parameter(0.25f, rule), gained_cut(rule.gain_power(), 0.25f));
}

TEST(MacetProjection, MidpointLandsOnTheTangentPlane) {
  const double m[3] = {0.5, 0, 0}, c[3] = {0.2, 0, 0};
  const double n[3] = {1 / std::sqrt(2.0), 1 / std::sqrt(2.0), 0};
  double v[3];
  EXPECT_FALSE(project_midpoint(m, c, n, 10.0, 1.0, v));
  EXPECT_NEAR((v[0] - c[0]) * n[0] + (v[1] - c[1]) * n[1], 0.0, 1e-12);  // on the plane through c
  EXPECT_NEAR(v[0], 0.35, 1e-12);
  EXPECT_NEAR(v[1], -0.15, 1e-12);
  EXPECT_TRUE(project_midpoint(m, c, n, 0.1, 1.0, v));  // shortened, same direction
  EXPECT_NEAR(std::hypot(v[0] - c[0], v[1] - c[1]), 0.1, 1e-12);
  EXPECT_FALSE(project_midpoint(m, c, n, 10.0, 0.5, v));  // half the move
  EXPECT_NEAR(v[0], 0.275, 1e-12);
  EXPECT_NEAR(v[1], -0.075, 1e-12);
}

struct Policy {
  const char* name;
  double displace;
  Macet macet;
};
const Policy kPolicies[] = {{"linear", 0.0, Macet::None},
                            {"displace", 0.3, Macet::None},
                            {"projection", 0.0, Macet::Projection},
                            {"projection_displace", 0.3, Macet::Projection},
                            {"transform", 0.0, Macet::Transform},
                            {"transform_displace", 0.3, Macet::Transform},
                            {"warp", 0.0, Macet::Warp},
                            {"warp_displace", 0.3, Macet::Warp}};

class EveryPolicyAndTable : public ::testing::TestWithParam<std::tuple<Policy, Table>> {
 protected:
  ExtractOptions options() const {
    ExtractOptions o = ExtractOptions::plain(0.0);
    o.displace = std::get<0>(GetParam()).displace;
    o.macet = std::get<0>(GetParam()).macet;
    o.table = std::get<1>(GetParam());
    o.normals = true;
    return o;
  }
};
INSTANTIATE_TEST_SUITE_P(All, EveryPolicyAndTable, ::testing::Combine(::testing::ValuesIn(kPolicies),
                                                                      ::testing::Values(Table::Classic, Table::EdgeGroup,
                                                                                        Table::Dynamic)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param).name) + "_" + table_name(std::get<1>(info.param));
                         });

void expect_closed(const Mesh& m, std::int64_t euler) {
  ASSERT_GT(m.triangle_count(), 100u);
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.unreferenced_vertices, 0u);
  EXPECT_EQ(q.euler_characteristic, euler);
  for (float c : m.positions) ASSERT_TRUE(std::isfinite(c));
  for (float c : m.normals) ASSERT_TRUE(std::isfinite(c));
}

TEST_P(EveryPolicyAndTable, SphereStaysClosed) {
  const Dims dims{48, 48, 48};
  const auto f = test::sphere_field(dims, {23.3, 24.1, 23.7}, 17.0);
  expect_closed(extract(test::view_of(f, dims, {1.0, 1.2, 0.9}), options()), 2);
}

TEST_P(EveryPolicyAndTable, TorusStaysClosed) {
  const Dims dims{64, 64, 32};
  const auto f = test::torus_field(dims, {31.4, 32.2, 15.6}, 19.0, 7.0);
  expect_closed(extract(test::view_of(f, dims), options()), 0);
}

TEST_P(EveryPolicyAndTable, ThinAndFlatInputsGiveNoNaN) {
  // One voxel thick with a NaN next to the surface, and a plateau where gradients vanish.
  const Dims dims{20, 20, 3};
  auto f = test::sample_field(dims, [](double x, double y, double z) { return float(z == 1 && x > 5 && x < 15 ? 1.0 : 0.0); });
  f[std::size_t(7 + 20 * (10 + 20 * 1))] = std::nanf("");
  ExtractStats stats;
  ExtractOptions o = options();
  o.isovalue = 0.5;
  const Mesh m = extract(test::view_of(f, dims), o, &stats);
  EXPECT_GT(m.triangle_count(), 0u);
  for (float c : m.positions) ASSERT_TRUE(std::isfinite(c));
  for (float c : m.normals) ASSERT_TRUE(std::isfinite(c));
  EXPECT_EQ(measure_quality(m).duplicate_vertices, 0u);
}

TEST(MacetProjection, ImprovesTheWorstTriangleAndStaysNearTheSurface) {
  const Dims dims{48, 48, 48};
  const Vec3 c{23.3, 24.1, 23.7};
  const auto f = test::sphere_field(dims, c, 17.0);
  ExtractOptions plain = ExtractOptions::plain(0.0), macet = ExtractOptions::plain(0.0);
  macet.macet = Macet::Projection;
  macet.displace = 0.3;
  macet.table = Table::Dynamic;
  ExtractStats stats;
  const Mesh a = extract(test::view_of(f, dims), plain), b = extract(test::view_of(f, dims), macet, &stats);
  EXPECT_GT(measure_quality(b).min, 5 * measure_quality(a).min);
  EXPECT_GT(stats.vertices_moved, b.vertex_count() / 2);
  EXPECT_LE(stats.max_displacement, 1.0);
  // Without displacement the cut points are on the sphere and the projection stays on
  // their tangent planes, within half a cell: about (1/2)^2 / (2 r) off the sphere.
  macet.displace = 0.0;
  const Mesh p = extract(test::view_of(f, dims), macet);
  for (std::size_t i = 0; i < p.vertex_count(); ++i) {
    const double d = std::hypot(p.positions[3 * i] - c[0], p.positions[3 * i + 1] - c[1], p.positions[3 * i + 2] - c[2]);
    ASSERT_NEAR(d, 17.0, 0.05);
  }
}

TEST(MacetTransform, MovesVerticesAlongTheSurfaceAndKeepsThemOnIt) {
  const Dims dims{48, 48, 48};
  const Vec3 c{23.3, 24.1, 23.7};
  const auto f = test::sphere_field(dims, c, 17.0);
  ExtractOptions plain = ExtractOptions::plain(0.0), transform = ExtractOptions::plain(0.0);
  transform.macet = Macet::Transform;
  transform.table = Table::Dynamic;
  ExtractStats stats;
  const Mesh a = extract(test::view_of(f, dims), plain), b = extract(test::view_of(f, dims), transform, &stats);
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  EXPECT_GT(measure_quality(b).min, 5 * measure_quality(a).min);
  EXPECT_GT(stats.vertices_moved, b.vertex_count() / 2);
  // Every vertex is a root of the trilinear interpolant of a distance field inside the
  // cells around its edge: within the interpolant's error of the sphere, and within one
  // cell of its plain cut point.
  EXPECT_LE(stats.max_displacement, std::sqrt(3.0));
  for (std::size_t i = 0; i < b.vertex_count(); ++i) {
    const double d = std::hypot(b.positions[3 * i] - c[0], b.positions[3 * i + 1] - c[1], b.positions[3 * i + 2] - c[2]);
    ASSERT_NEAR(d, 17.0, 0.05);
  }
}

TEST(MacetTransform, TrilinearInterpolantReproducesSamplesAndLinearFields) {
  const Dims dims{5, 4, 3};
  const auto lin = test::sample_field(dims, [](double x, double y, double z) { return float(2 * x - 3 * y + 0.5 * z + 1); });
  struct Field {
    const std::vector<float>& v;
    Dims d;
    double value(std::int64_t x, std::int64_t y, std::int64_t z) const { return v[std::size_t(x + d[0] * (y + d[1] * z))]; }
    Dims dims() const { return d; }
    Vec3 spacing() const { return {1, 1, 1}; }
    Vec3 origin() const { return {0, 0, 0}; }
  } field{lin, dims};
  const double q[3] = {1.25, 2.5, 0.75};
  EXPECT_NEAR(trilinear(field, q), 2 * 1.25 - 3 * 2.5 + 0.5 * 0.75 + 1, 1e-12);
  const double corner[3] = {4, 3, 2};
  EXPECT_DOUBLE_EQ(trilinear(field, corner), double(lin.back()));
}

}  // namespace
}  // namespace eg
