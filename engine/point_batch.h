// What the vertex pass computes per grid point (the central-difference gradient and, under
// Macet::Warp, the point's warp: engine/macet_warp.h), for a batch of points at a time in
// structure-of-arrays form: the caller gathers each point's value and six axis neighbours,
// place_point_batch computes every point in one loop, which vectorizes (an AVX2 clone is
// chosen at load time, engine/place_edge_batch.cpp), and the caller scatters the results.
// The same bits as one point at a time: the loop has only +, -, *, /, sqrt and selects.
#pragma once

#include <cstddef>

#include "engine/macet_warp.h"
#include "engine/vertex_placement.h"

namespace eg {

template <class Real>
struct PointBatch {
  static constexpr std::size_t kSize = 256;
  std::size_t count = 0;
  // Inputs per point: its value, its neighbours {x-, x+, y-, y+, z-, z+} (a missing one
  // given as the value itself), the x gradient span and the x move bounds (0 toward a grid
  // face the point lies on, else unbounded).
  Real v[kSize], nb[6][kSize], span_x[kSize], lo_x[kSize], hi_x[kSize];
  // Outputs.
  Real gradient[3][kSize];
  Real sigma[kSize], length[kSize], move[3][kSize];  // the warp (warp only)
};

// What the points of a batch share: they lie on one grid row.
template <class Real>
struct PointRow {
  Real span_y = 0, span_z = 0;          // gradient spans
  Real lo_y = 0, hi_y = 0, lo_z = 0, hi_z = 0;  // move bounds
  Real h[3] = {0, 0, 0};                // spacing (the warp's cut distances)
};

template <class Real>
[[gnu::always_inline]] inline void place_points(PointBatch<Real>& b, const PointRow<Real>& row, bool warp,
                                                const WarpConstants<Real>& c) {
  const std::size_t n = b.count;
  if (!warp) {
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) {
      b.gradient[0][i] = gradient_component(b.nb[0][i], b.nb[1][i], b.span_x[i]);
      b.gradient[1][i] = gradient_component(b.nb[2][i], b.nb[3][i], row.span_y);
      b.gradient[2][i] = gradient_component(b.nb[4][i], b.nb[5][i], row.span_z);
    }
    return;
  }
  // Locals, so that the loop reads no shared value through a pointer its stores could alias.
  const WarpConstants<Real> k = c;
  const Real span_y = row.span_y, span_z = row.span_z, h[3] = {row.h[0], row.h[1], row.h[2]};
  const Real lo_y = row.lo_y, hi_y = row.hi_y, lo_z = row.lo_z, hi_z = row.hi_z;
  const Real* __restrict v = b.v;
  const Real* __restrict n0 = b.nb[0];
  const Real* __restrict n1 = b.nb[1];
  const Real* __restrict n2 = b.nb[2];
  const Real* __restrict n3 = b.nb[3];
  const Real* __restrict n4 = b.nb[4];
  const Real* __restrict n5 = b.nb[5];
  const Real* __restrict sx = b.span_x;
  const Real* __restrict lx = b.lo_x;
  const Real* __restrict hx = b.hi_x;
  Real* __restrict g0 = b.gradient[0];
  Real* __restrict g1 = b.gradient[1];
  Real* __restrict g2 = b.gradient[2];
  Real* __restrict m0 = b.move[0];
  Real* __restrict m1 = b.move[1];
  Real* __restrict m2 = b.move[2];
  Real* __restrict sigma = b.sigma;
  Real* __restrict length = b.length;
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    const Real nb[6] = {n0[i], n1[i], n2[i], n3[i], n4[i], n5[i]};
    const Real g[3] = {gradient_component(nb[0], nb[1], sx[i]), gradient_component(nb[2], nb[3], span_y),
                       gradient_component(nb[4], nb[5], span_z)};
    const Real lo[3] = {lx[i], lo_y, lo_z}, hi[3] = {hx[i], hi_y, hi_z};
    const WarpPoint<Real> w = warp_point(v[i], nb, g, h, lo, hi, k);
    g0[i] = g[0], g1[i] = g[1], g2[i] = g[2];
    m0[i] = w.move[0], m1[i] = w.move[1], m2[i] = w.move[2];
    sigma[i] = w.sigma;
    length[i] = w.gradient_length;
  }
}

// place_points in the widest vector instructions the CPU has (engine/place_edge_batch.cpp).
void place_point_batch(PointBatch<float>& b, const PointRow<float>& row, bool warp, const WarpConstants<float>& c);
void place_point_batch(PointBatch<double>& b, const PointRow<double>& row, bool warp, const WarpConstants<double>& c);

}  // namespace eg
