// Per-vertex values (add_vertex_values, --values): trilinear on the cell at each vertex,
// so a linear field comes back exactly at any vertex position and the volume itself gives
// the isovalue at plain Marching Cubes vertices; out of core gives the in-core values.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"
#include "support/error_of.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::HasSubstr;
using test::error_of;

const Dims kDims{37, 30, 26};
const Vec3 kSpacing{0.5, 1.25, 2.0}, kOrigin{-3, 4, 10};

std::vector<float> torus() { return test::torus_field(kDims, {18.2, 14.6, 12.3}, 9.0, 4.0); }

// 2x - 3y + 0.5z + 7 in index coordinates: trilinear interpolation reproduces it.
std::vector<double> linear_field() {
  std::vector<double> f(std::size_t(kDims[0] * kDims[1] * kDims[2]));
  for (std::int64_t z = 0; z < kDims[2]; ++z)
    for (std::int64_t y = 0; y < kDims[1]; ++y)
      for (std::int64_t x = 0; x < kDims[0]; ++x)
        f[std::size_t((z * kDims[1] + y) * kDims[0] + x)] = 2.0 * x - 3.0 * y + 0.5 * z + 7;
  return f;
}

double linear_at(const float* p) {
  const double u[3] = {(p[0] - kOrigin[0]) / kSpacing[0], (p[1] - kOrigin[1]) / kSpacing[1], (p[2] - kOrigin[2]) / kSpacing[2]};
  return 2.0 * u[0] - 3.0 * u[1] + 0.5 * u[2] + 7;
}

TEST(Values, LinearFieldComesBackAtEveryVertex) {
  const std::vector<float> field = torus();
  const std::vector<double> linear = linear_field();
  const VolumeView values{linear.data(), kDims, VoxelType::Float64, kSpacing, kOrigin};
  for (const ExtractOptions& options : {ExtractOptions::plain(0.0), ExtractOptions::quality(0.0)}) {
    Mesh m = extract(test::view_of(field, kDims, kSpacing, kOrigin), options);
    ASSERT_GT(m.vertex_count(), 1000u);
    add_vertex_values(m, values);
    ASSERT_EQ(m.values.size(), m.vertex_count());
    double worst = 0;
    for (std::size_t v = 0; v < m.vertex_count(); ++v)
      worst = std::max(worst, std::abs(m.values[v] - linear_at(&m.positions[3 * v])));
    EXPECT_LT(worst, 1e-4);  // float positions and values
  }
}

TEST(Values, TheVolumeItselfGivesTheIsovalueAtPlainVertices) {
  const std::vector<float> field = torus();
  const VolumeView view = test::view_of(field, kDims, kSpacing, kOrigin);
  Mesh m = extract(view, ExtractOptions::plain(0.0));
  add_vertex_values(m, view);
  // Up to the clamp of cut points to [2^-10, 1 - 2^-10] of their edge (a distance field:
  // about 2^-10 of a sample step) and float rounding.
  double worst = 0;
  for (float v : m.values) worst = std::max(worst, double(std::abs(v)));
  EXPECT_LT(worst, 2.5 * 2.0 / 1024);
}

// Vertices by position (the bricked mesh numbers them differently).
std::map<std::array<float, 3>, float> values_by_position(const Mesh& m) {
  std::map<std::array<float, 3>, float> out;
  for (std::size_t v = 0; v < m.vertex_count(); ++v)
    out[{m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]}] = m.values[v];
  return out;
}

TEST(Values, OutOfCoreEqualsInCore) {
  const std::vector<float> field = torus();
  std::vector<float> other(field.size());
  for (std::size_t i = 0; i < other.size(); ++i) other[i] = std::sin(0.37f * float(i % 101)) * float(i % 7);
  const VolumeView view = test::view_of(field, kDims, kSpacing, kOrigin);
  const VolumeView values = test::view_of(other, kDims, kSpacing, kOrigin);
  ExtractOptions transform = ExtractOptions::quality(0.0);
  transform.macet = Macet::Transform;
  transform.macet_max_move = 1.5;
  ExtractOptions no_repair = ExtractOptions::quality(0.0);
  no_repair.repair = false;
  for (const ExtractOptions& options : {ExtractOptions::plain(0.0), ExtractOptions::quality(0.0), no_repair, transform}) {
    Mesh in_core = extract(view, options);
    add_vertex_values(in_core, values);
    const auto source = view_source(view), values_source = view_source(values);
    BrickOptions bricks;
    bricks.brick = 8;
    bricks.values = values_source.get();
    const Mesh bricked = extract_bricked(*source, options, bricks);
    ASSERT_EQ(bricked.values.size(), bricked.vertex_count());
    EXPECT_TRUE(values_by_position(bricked) == values_by_position(in_core));
  }
}

// A rotated, mirrored grid: in core the world positions map back through the direction
// matrix, out of core the pieces are sampled before they are moved to world space.
TEST(Values, OrientedVolumes) {
  const std::vector<float> field = torus();
  VolumeView view = test::view_of(field, kDims, kSpacing, kOrigin);
  view.direction = Mat3{0, 1, 0, -1, 0, 0, 0, 0, -1};  // x -> -y... a rotation and a mirror
  Mesh in_core = extract(view, ExtractOptions::plain(0.0));
  add_vertex_values(in_core, view);
  double worst = 0;
  for (float v : in_core.values) worst = std::max(worst, double(std::abs(v)));
  EXPECT_LT(worst, 2.5 * 2.0 / 1024);  // on the isosurface, as on an axis-aligned grid
  const auto source = view_source(view), values = view_source(view);
  BrickOptions bricks;
  bricks.brick = 8;
  bricks.values = values.get();
  const Mesh bricked = extract_bricked(*source, ExtractOptions::plain(0.0), bricks);
  // The same vertices; values equal up to rounding (in core the world positions are
  // mapped back to index space, out of core the frame positions are used directly).
  const auto a = values_by_position(bricked), b = values_by_position(in_core);
  ASSERT_EQ(a.size(), b.size());
  double differ = 0;
  for (auto ia = a.begin(), ib = b.begin(); ia != a.end(); ++ia, ++ib) {
    ASSERT_TRUE(ia->first == ib->first);
    differ = std::max(differ, double(std::abs(ia->second - ib->second)));
  }
  EXPECT_LT(differ, 1e-5);
}

TEST(Values, ExtractMeasuredChecksTheGrid) {
  const std::vector<float> field = torus();
  const VolumeView view = test::view_of(field, kDims, kSpacing, kOrigin);
  std::vector<float> small(std::size_t(10 * 10 * 10), 1.0f);
  const VolumeView values{small.data(), {10, 10, 10}, VoxelType::Float32, kSpacing, kOrigin};
  ExtractReport report;
  EXPECT_THAT(error_of([&] { extract_measured(view, ExtractOptions::plain(0.0), report, &values); }, ErrorCode::InvalidArgument),
              HasSubstr("the values volume has 10 x 10 x 10 samples, the volume 37 x 30 x 26"));
}

}  // namespace
}  // namespace eg
