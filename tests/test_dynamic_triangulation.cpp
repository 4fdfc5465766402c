// The dynamic table's rule on batches (engine/dynamic_triangulation.h) against the rule
// written out plainly: every legal triangulation rated triangle by triangle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "engine/case_polygons.h"
#include "engine/case_table.h"
#include "engine/dynamic_triangulation.h"

namespace eg {
namespace {

std::uint32_t bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

// radius_ratio_from_sides_f as it was, with a test of each side.
float ratio_with_side_tests(float a, float b, float c) {
  const float ratio = (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c);
  const float q = ratio > 0.0f ? (ratio < 1.0f ? ratio : 1.0f) : 0.0f;
  return a > 0.0f ? (b > 0.0f ? (c > 0.0f ? q : 0.0f) : 0.0f) : 0.0f;
}

TEST(DynamicTriangulation, RatioWithoutSideTestsHasTheSameBitsOnLengths) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const float tiny = std::numeric_limits<float>::denorm_min(), least = std::numeric_limits<float>::min();
  const float big = std::numeric_limits<float>::max();
  const std::vector<float> special = {0.0f, tiny, 3 * tiny, least, 1e-20f, 0.5f, 1.0f, 1.0f + 1e-7f, 2.0f, 3.0f, 1e20f, big, inf, nan};
  int zeros = 0;
  for (float a : special)
    for (float b : special)
      for (float c : special) {
        EXPECT_EQ(bits(radius_ratio_from_sides_f(a, b, c)), bits(ratio_with_side_tests(a, b, c))) << a << " " << b << " " << c;
        zeros += a == 0.0f || b == 0.0f || c == 0.0f;
      }
  EXPECT_EQ(zeros, 14 * 14 * 14 - 13 * 13 * 13);
  // Sides of random triangles, some degenerate (a zero side, collinear corners).
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 200000; ++i) {
    float p[3][3];
    for (auto& q : p)
      for (float& x : q) x = i % 4 == 0 ? std::round(u(rng) * 2.0f) : u(rng);
    auto side = [&](int s, int t) { return side_length(p[s][0] - p[t][0], p[s][1] - p[t][1], p[s][2] - p[t][2]); };
    const float a = side(1, 2), b = side(2, 0), c = side(0, 1);
    ASSERT_EQ(bits(radius_ratio_from_sides_f(a, b, c)), bits(ratio_with_side_tests(a, b, c)));
  }
}

// The rule written out: in polygon_triangulations order, the first legal triangulation
// whose worst radius ratio reaches kGoodTriangulation, else the best (ties: the first).
TriangulationChoice plain_rule(const float (*corner)[3], int n, std::uint64_t legal) {
  TriangulationChoice choice{0, -1.0f};
  const auto& all = polygon_triangulations(n);
  for (std::size_t k = 0; k < all.size(); ++k) {
    if (((legal >> k) & 1) == 0) continue;
    float worst = 2.0f;
    for (const LocalTriangle& t : all[k]) worst = std::fmin(worst, radius_ratio_f(corner[t[0]], corner[t[1]], corner[t[2]]));
    if (worst > choice.worst) choice = {k, worst};
    if (choice.worst >= kGoodTriangulation) break;
  }
  return choice;
}

TEST(DynamicTriangulation, BatchesChooseAsThePlainRule) {
  // Polygons around a circle with jittered corners: some regular (their first
  // triangulation reaches the bar at once), some long and thin (none does), with the
  // legal masks of the dynamic table's polygons and masks without the first one.
  const CaseTable& table = dynamic_case_table();
  std::vector<std::uint64_t> masks[CaseTable::kMaxPolygonSize + 1];
  for (int c = 0; c < 256; ++c)
    for (int i = 0; i < table.polygon_count[c]; ++i) {
      const CaseTable::Polygon& poly = table.polygons[c][i];
      if (poly.size >= 4) masks[poly.size].push_back(poly.legal);
    }
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int misses = 0, firsts = 0;
  for (int n = 4; n <= CaseTable::kMaxPolygonSize; ++n) {
    ASSERT_FALSE(masks[n].empty());
    masks[n].push_back(masks[n][0] & ~std::uint64_t(1));
    for (int round = 0; round < 40; ++round) {
      PolygonBatch<128> b;
      b.n = n;
      b.count = round % 5 == 0 ? 1 + std::size_t(round) : 128;
      std::vector<std::array<float[3], CaseTable::kMaxPolygonSize>> corners(b.count);
      const float stretch = 1.0f + 4.0f * float(round % 4);
      for (std::size_t p = 0; p < b.count; ++p) {
        for (int c = 0; c < n; ++c) {
          const float angle = 6.2831853f * float(c) / float(n);
          const float at[3] = {stretch * std::cos(angle) + 0.3f * u(rng), std::sin(angle) + 0.3f * u(rng), 0.2f * u(rng)};
          for (int a = 0; a < 3; ++a) corners[p][std::size_t(c)][a] = at[a];
          b.x[c][p] = at[0], b.y[c][p] = at[1], b.z[c][p] = at[2];
        }
        b.legal[p] = masks[n][(p + std::size_t(round)) % masks[n].size()];
      }
      choose_triangulations(b);
      for (std::size_t p = 0; p < b.count; ++p) {
        const TriangulationChoice want = plain_rule(corners[p].data(), n, b.legal[p]);
        ASSERT_EQ(b.index[p], want.index) << "n " << n << " round " << round << " polygon " << p;
        ASSERT_EQ(bits(b.worst[p]), bits(want.worst));
        // One polygon at a time (the repair pass's call) chooses the same.
        CaseTable::Polygon poly;
        poly.size = std::uint8_t(n);
        poly.legal = b.legal[p];
        Point3d at[CaseTable::kMaxPolygonSize];
        for (int c = 0; c < n; ++c)
          for (int a = 0; a < 3; ++a) at[c][std::size_t(a)] = double(corners[p][std::size_t(c)][a]);
        const TriangulationChoice one = best_triangulation(poly, at);
        ASSERT_EQ(one.index, want.index);
        ASSERT_EQ(bits(one.worst), bits(want.worst));
        firsts += want.index == 0 && (b.legal[p] & 1) != 0;
        misses += !((b.legal[p] & 1) != 0 && want.index == 0 && want.worst >= kGoodTriangulation);
      }
    }
  }
  // Both paths of choose_triangulations ran: polygons taking their first triangulation
  // at once, and polygons rated in full.
  EXPECT_GT(firsts, 1000);
  EXPECT_GT(misses, 1000);
}

}  // namespace
}  // namespace eg
