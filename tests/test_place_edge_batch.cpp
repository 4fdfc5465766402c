// place_edge_batch and place_point_batch (engine/place_edge_batch.cpp) run the copy of
// the batch loops compiled for the CPU's widest vectors (AVX2 where there is one). It must give the bits
// of the same loops compiled here for baseline x86-64 (SSE2, no FMA), for every cut
// policy, so that the output does not depend on the CPU. On a CPU without AVX2 both are
// the baseline copy and the test checks nothing more than determinism.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <memory>
#include <random>

#include "engine/point_batch.h"
#include "engine/vertex_placement.h"

namespace eg {
namespace {

template <class Real>
void random_batch(EdgeBatch<Real>& b, std::mt19937_64& rng, std::size_t n) {
  std::uniform_real_distribution<double> value(-1.0, 1.0), spacing(0.5, 2.0), share(0.0, 1.0);
  b.count = n;
  for (std::size_t i = 0; i < n; ++i) {
    // Exactly one end below the isovalue 0 (place_edges' precondition), sometimes a
    // tiny or flat difference, sometimes an infinite end.
    const double a = -0.001 - share(rng), c = 0.001 + share(rng);
    const bool flip = share(rng) < 0.5;
    b.f0[i] = Real(flip ? c : a), b.f1[i] = Real(flip ? a : c);
    if (i % 37 == 5) b.f1[i] = flip ? -std::numeric_limits<Real>::infinity() : std::numeric_limits<Real>::infinity();
    for (int k = 0; k < 3; ++k) {
      const bool flat = i % 11 == 3;
      b.g0[k][i] = flat ? Real(0) : Real(value(rng)), b.g1[k][i] = flat ? Real(0) : Real(value(rng));
      b.h[k][i] = Real(spacing(rng));
      b.lo[k][i] = k == 0 ? Real(0) : -b.h[k][i], b.hi[k][i] = b.h[k][i];
      b.move0[k][i] = Real(0.4 * value(rng) * b.h[k][i]), b.move1[k][i] = Real(0.4 * value(rng) * b.h[k][i]);
    }
    const bool still = i % 5 == 0;  // neither end moves: the plain cut
    b.sigma0[i] = still ? Real(0) : Real(0.3 * share(rng)), b.sigma1[i] = still ? Real(0) : Real(0.3 * share(rng));
    b.length0[i] = Real(share(rng) * 2), b.length1[i] = Real(share(rng) * 2);
  }
}

template <class Real>
void expect_same_bits(const CutPolicy& cut, bool normals) {
  std::mt19937_64 rng(7);
  const PlacementRule<Real> rule(cut);
  for (std::size_t n : {std::size_t(1), std::size_t(7), EdgeBatch<Real>::kSize}) {
    auto wide = std::make_unique<EdgeBatch<Real>>(), base = std::make_unique<EdgeBatch<Real>>();
    random_batch(*wide, rng, n);
    std::memcpy(base.get(), wide.get(), sizeof(EdgeBatch<Real>));
    place_edge_batch(*wide, Real(0), rule, normals);
    place_edges(*base, Real(0), rule, normals);
    move_distances(*base);
    auto same = [&](const void* a, const void* b, std::size_t bytes, const char* what) {
      EXPECT_EQ(std::memcmp(a, b, bytes), 0) << what << " differs, n = " << n;
    };
    for (int k = 0; k < 3; ++k) {
      same(wide->offset[k], base->offset[k], n * sizeof(Real), "offset");
      same(wide->normal[k], base->normal[k], n * sizeof(Real), "normal");
    }
    same(wide->t_plain, base->t_plain, n * sizeof(Real), "t_plain");
    same(wide->moved, base->moved, n * sizeof(double), "moved");
    same(wide->flat, base->flat, n * sizeof(wide->flat[0]), "flat");
    same(wide->shortened, base->shortened, n * sizeof(wide->shortened[0]), "shortened");
  }
}

TEST(PlaceEdgeBatch, GivesTheBaselineLoopsBitsForEveryPolicy) {
  CutPolicy plain, gain, weak_gain, warp, projection, warp_gain;
  gain.gain = 0.3;
  weak_gain.gain = 0.1;
  warp.macet = Macet::Warp;
  warp_gain.macet = Macet::Warp, warp_gain.gain = 0.3;  // the default mode's
  projection.macet = Macet::Projection;
  CutPolicy edge_normal = projection;
  edge_normal.normal = NormalEstimate::EdgeDerivative;
  for (const CutPolicy& cut : {plain, gain, weak_gain, warp, warp_gain, projection, edge_normal})
    for (bool normals : {false, true}) {
      expect_same_bits<float>(cut, normals);
      expect_same_bits<double>(cut, normals);
    }
}

// The batch's gain is the scalar rule of the same precision (gained_cut, what the
// lattices' cut_parameter calls): float for vertices placed in float, double otherwise.
template <class Real>
void expect_scalar_gain(double g) {
  std::mt19937_64 rng(5);
  CutPolicy cut;
  cut.gain = g;
  const PlacementRule<Real> rule(cut);
  auto b = std::make_unique<EdgeBatch<Real>>();
  random_batch(*b, rng, EdgeBatch<Real>::kSize);
  place_edge_batch(*b, Real(0), rule, false);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < b->count; ++i) {
    const Real t = cut_parameter(b->t_plain[i], rule);
    EXPECT_EQ(b->offset[0][i], t * b->h[0][i]) << "edge " << i << ", g = " << g;
    moved += t != b->t_plain[i];
  }
  EXPECT_GT(moved, b->count / 2);  // the gain moved most cut points
}

TEST(PlaceEdgeBatch, GainIsTheScalarRuleOfItsPrecision) {
  for (double g : {0.1, 0.3, 0.45}) {
    expect_scalar_gain<float>(g);
    expect_scalar_gain<double>(g);
  }
}

template <class Real>
void expect_same_point_bits(bool warp) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> value(-1.0, 1.0), share(0.0, 1.0);
  CutPolicy cut;
  cut.macet = Macet::Warp;
  const WarpConstants<Real> c = warp_constants<Real>(cut, {1.0, 0.5, 2.0}, 0.0);
  const Real spacing[3] = {Real(1.0), Real(0.5), Real(2.0)};
  auto wide = std::make_unique<PointBatch<Real>>(), base = std::make_unique<PointBatch<Real>>();
  const std::size_t n = PointBatch<Real>::kSize - 3;
  wide->count = n;
  for (std::size_t i = 0; i < n; ++i) {
    // Points near the isovalue 0 (the warp moves them), some on it, some flat, some NaN.
    wide->v[i] = Real(i % 17 == 0 ? 0.0 : 0.3 * value(rng));
    for (int k = 0; k < 6; ++k) wide->nb[k][i] = i % 13 == 1 ? wide->v[i] : Real(value(rng));
    if (i % 29 == 7) wide->nb[3][i] = std::numeric_limits<Real>::quiet_NaN();
    // Every combination of grid faces (a point of a one-sample axis has neither neighbour).
    wide->neighbours[i] = std::int32_t((i * 37) % 64);
  }
  std::memcpy(base.get(), wide.get(), sizeof(PointBatch<Real>));
  place_point_batch(*wide, spacing, warp, c);
  place_points(*base, spacing, warp, c);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(std::memcmp(wide->gradient[a], base->gradient[a], n * sizeof(Real)), 0);
  if (!warp) return;
  for (int a = 0; a < 3; ++a) EXPECT_EQ(std::memcmp(wide->move[a], base->move[a], n * sizeof(Real)), 0);
  EXPECT_EQ(std::memcmp(wide->sigma, base->sigma, n * sizeof(Real)), 0);
  EXPECT_EQ(std::memcmp(wide->length, base->length, n * sizeof(Real)), 0);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < n; ++i) moved += base->sigma[i] > 0;
  EXPECT_GT(moved, n / 10);  // the batch exercises the warp, not only points that stay
}

TEST(PlacePointBatch, GivesTheBaselineLoopsBits) {
  for (bool warp : {false, true}) {
    expect_same_point_bits<float>(warp);
    expect_same_point_bits<double>(warp);
  }
}

TEST(PlaceEdgeBatch, MoveDistancesAreTheDisplacementInCells) {
  EdgeBatch<double> b;
  b.count = 1;
  b.t_plain[0] = 0.25;
  b.h[0][0] = 2.0, b.h[1][0] = 1.0, b.h[2][0] = 4.0;
  b.offset[0][0] = 0.5 + 2.0 * 0.3, b.offset[1][0] = 0.4, b.offset[2][0] = 0.0;  // 0.3 and 0.4 cells
  move_distances(b);
  EXPECT_NEAR(b.moved[0], 0.5, 1e-12);
}

}  // namespace
}  // namespace eg
