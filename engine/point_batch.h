// What the vertex pass computes per grid point (the central-difference gradient and, under
// Macet::Warp, the point's warp: engine/macet_warp.h), for a batch of points at a time in
// structure-of-arrays form: the caller gathers each point's value and six axis neighbours,
// place_point_batch computes every point in one loop, which vectorizes (an AVX2 clone is
// chosen at load time, engine/place_edge_batch.cpp), and the caller scatters the results.
// The same bits as one point at a time: the loop has only +, -, *, /, sqrt and selects.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "engine/macet_warp.h"
#include "engine/vertex_placement.h"

namespace eg {

// Which of a grid point's six axis neighbours exist (bit 2a: the lower one along axis a,
// bit 2a + 1: the upper one): off on a grid face the point lies on.
inline std::int32_t neighbour_bits(bool lower, bool upper, int axis) {
  return (std::int32_t(lower) | std::int32_t(upper) << 1) << (2 * axis);
}

template <class Real>
struct PointBatch {
  static constexpr std::size_t kSize = 256;
  static constexpr std::size_t kLanes = 8;  // the widest vector of floats (AVX2)
  static std::size_t padded(std::size_t n) { return (n + kLanes - 1) / kLanes * kLanes; }
  std::size_t count = 0;
  // Inputs per point: its value, its neighbours {x-, x+, y-, y+, z-, z+} (a missing one
  // given as the value itself) and which of them exist (neighbour_bits). Its gradient
  // spans ((number of neighbours) x spacing, per axis) and its move bounds (0 toward a
  // grid face the point lies on, else unbounded) follow from those bits in the loop, so
  // the gather, the vertex pass's largest part (`perf`), writes one input, not nine.
  // Points of several rows share a batch.
  Real v[kSize], nb[6][kSize];
  std::int32_t neighbours[kSize];
  // Outputs.
  Real gradient[3][kSize];
  Real sigma[kSize], length[kSize], move[3][kSize];  // the warp (warp only)
};

// The gradient span along axis a of a point with these neighbour bits: 0, 1 or 2
// spacings (exact: Real(n) * h is the double n * spacing rounded, for n <= 2).
template <class Real>
[[gnu::always_inline]] inline Real neighbour_span(std::int32_t bits, int a, Real h) {
  return Real(((bits >> (2 * a)) & 1) + ((bits >> (2 * a + 1)) & 1)) * h;
}

// The loops run over the batch rounded up to whole vectors (kLanes points): the batches
// of the vertex pass are often a few points, and the scalar remainder loop took most of
// the time (`perf annotate` of the warp on Bonsai). The extra lanes compute from whatever
// their inputs hold (zeros or an earlier batch's points: finite, and read by nobody).
// `spacing` is the grid's (gradient spans, the warp's cut distances).
template <class Real>
[[gnu::always_inline]] inline void place_points(PointBatch<Real>& b, const Real (&spacing)[3], bool warp,
                                                const WarpConstants<Real>& c) {
  const std::size_t n = PointBatch<Real>::padded(b.count);
  const Real* __restrict n0 = b.nb[0];
  const Real* __restrict n1 = b.nb[1];
  const Real* __restrict n2 = b.nb[2];
  const Real* __restrict n3 = b.nb[3];
  const Real* __restrict n4 = b.nb[4];
  const Real* __restrict n5 = b.nb[5];
  const std::int32_t* __restrict bits = b.neighbours;
  Real* __restrict g0 = b.gradient[0];
  Real* __restrict g1 = b.gradient[1];
  Real* __restrict g2 = b.gradient[2];
  // Locals, so that the loops read no shared value through a pointer their stores could alias.
  const Real h[3] = {spacing[0], spacing[1], spacing[2]};
  if (!warp) {
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) {
      g0[i] = gradient_component(n0[i], n1[i], neighbour_span(bits[i], 0, h[0]));
      g1[i] = gradient_component(n2[i], n3[i], neighbour_span(bits[i], 1, h[1]));
      g2[i] = gradient_component(n4[i], n5[i], neighbour_span(bits[i], 2, h[2]));
    }
    return;
  }
  const WarpConstants<Real> k = c;
  const Real inf = std::numeric_limits<Real>::infinity();
  const Real* __restrict v = b.v;
  Real* __restrict m0 = b.move[0];
  Real* __restrict m1 = b.move[1];
  Real* __restrict m2 = b.move[2];
  Real* __restrict sigma = b.sigma;
  Real* __restrict length = b.length;
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    const Real nb[6] = {n0[i], n1[i], n2[i], n3[i], n4[i], n5[i]};
    const std::int32_t f = bits[i];
    const Real g[3] = {gradient_component(nb[0], nb[1], neighbour_span(f, 0, h[0])),
                       gradient_component(nb[2], nb[3], neighbour_span(f, 1, h[1])),
                       gradient_component(nb[4], nb[5], neighbour_span(f, 2, h[2]))};
    Real lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = (f >> (2 * a)) & 1 ? -inf : Real(0);
      hi[a] = (f >> (2 * a + 1)) & 1 ? inf : Real(0);
    }
    const WarpPoint<Real> w = warp_point(v[i], nb, g, h, lo, hi, k);
    g0[i] = g[0], g1[i] = g[1], g2[i] = g[2];
    m0[i] = w.move[0], m1[i] = w.move[1], m2[i] = w.move[2];
    sigma[i] = w.sigma;
    length[i] = w.gradient_length;
  }
}

// place_points in the widest vector instructions the CPU has (engine/place_edge_batch.cpp).
void place_point_batch(PointBatch<float>& b, const float (&spacing)[3], bool warp, const WarpConstants<float>& c);
void place_point_batch(PointBatch<double>& b, const double (&spacing)[3], bool warp, const WarpConstants<double>& c);

}  // namespace eg
