// Macet as a grid-point warp — OUR RECONSTRUCTION. The Edge Groups paper (Section 4.2)
// describes Macet as "warping the locations of the MC grid before generating the mesh",
// "by moving the location of grid points": each grid point near the surface moves once,
// so all its edges move together, and the vertices are the cuts of the warped edges.
// The Macet paper itself is not available to us; this rule was found by a search over
// triggers, amounts and gradient estimates against the paper's Table 2 (docs/macet_warp.md,
// bench/macet_warp_search.sh) and reaches or exceeds all 16 of its Macet figures.
//
// World units; h = spacing; f = value - iso; a point is below when f < 0 (Bourke's rule);
// an edge is active when its ends are on different sides.
//
//  Per grid point p (from p and its 6 axis neighbours only: a halo of one sample):
//   g      central-difference gradient, one-sided on the grid boundary (the kernel's);
//   d      = |f| / |g|, the first-order distance to the surface;
//   tmin   = the smallest cut distance f_p / (f_p - f_q) * h_axis over p's active edges;
//   dd     = min(d, tmin);
//   sigma  = D - dd when dd < D and 0 < |g| < inf, else 0: the distance deficit, D the
//            trigger distance (CutPolicy::warp_distance cells of the smallest spacing);
//   move   = side(f) * F * sigma * g / |g|: away from the surface, keeping p's side, F the
//            fraction of the deficit moved (CutPolicy::strength). If a component exceeds
//            kWarpCap cells, move and sigma are scaled down so none does (warped cells
//            never invert; with D F = 0.2 it does not trigger); a point on the grid's
//            boundary does not leave the grid.
//  Per active edge a -> b (a the lower end), symmetric in a and b:
//   G      = max(|g_a|, |g_b|, |f_b - f_a| / h), one slope for the edge;
//   t      = (|f_a| + sigma_a G) / (|f_a| + |f_b| + (sigma_a + sigma_b) G): the cut of the
//            edge's linear model with each moved end given the value it would have at the
//            distance D from the surface (the full deficit, while the point itself moves
//            F of it). Always inside (0, 1): no grid point changes side, so the topology is
//            plain MC's. An edge whose ends both stay keeps its plain cut, bit for bit.
//   then the clamp, Perlin's gain when set (Macet + Displ), the clamp again;
//   vertex = a' + t (b' - a'), a' = a + move_a, b' = b + move_b.
//
// The value offset, not the geometric move, does most of the work: with F -> 0 the rule
// still reaches about 0.97x the paper, a consistent warp (value offset = the move) only
// 0.76x (docs/macet_warp.md). Every step is +, -, *, /, sqrt and selects (warp_cut
// without branches, so the kernel's loop over a batch of edges vectorizes and gives the
// bits of the scalar path; so does warp_point, in the loop of engine/point_batch.h).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"

namespace eg {

// Gradients at most this long give no direction: the point does not move.
inline constexpr double kWarpMinGradient = 1e-9;
// The largest move of a grid point along any axis, in cells: below half a cell, so no
// point reaches its neighbour's Voronoi cell and no warped cell inverts.
inline constexpr double kWarpCap = 0.45;

// The warp's constants in the placement precision.
template <class Real>
struct WarpConstants {
  Real iso = 0;
  Real distance = 0;  // D, world units
  Real fraction = 0;  // F
  Real cap[3] = {0, 0, 0};  // kWarpCap cells per axis, world units
};

template <class Real>
WarpConstants<Real> warp_constants(const CutPolicy& cut, const Vec3& spacing, double iso) {
  WarpConstants<Real> c;
  c.iso = Real(iso);
  c.distance = Real(cut.warp_distance * std::min({spacing[0], spacing[1], spacing[2]}));
  c.fraction = Real(cut.strength);
  for (int a = 0; a < 3; ++a) c.cap[a] = Real(kWarpCap * spacing[a]);
  return c;
}

// What the warp computes for one grid point, read by its edges.
template <class Real>
struct WarpPoint {
  Real sigma = 0;            // the distance deficit (world units; 0: the point stays)
  Real gradient_length = 0;  // |g|
  Real move[3] = {0, 0, 0};  // its displacement, grid axes, world units
};

// The warp of one grid point of value v with axis neighbours n = {x-, x+, y-, y+, z-, z+}
// (a missing neighbour on the grid boundary given as v itself: no edge), gradient g,
// spacing h, and the bounds lo <= move <= hi that keep it inside the grid (0 toward a
// boundary it lies on, else unbounded).
template <class Real>
[[gnu::always_inline]] inline WarpPoint<Real> warp_point(Real v, const Real (&n)[6], const Real (&g)[3], const Real (&h)[3],
                                                        const Real (&lo)[3], const Real (&hi)[3],
                                                        const WarpConstants<Real>& c) {
  // Without branches (selects only), so that the kernel's loop over a block of points
  // vectorizes; a quotient that does not count is computed and discarded (the results
  // are the bits of the rule above).
  const Real inf = std::numeric_limits<Real>::infinity();
  const Real f = v - c.iso;
  const bool below = f < Real(0);
  Real tmin = inf;
  for (int k = 0; k < 6; ++k) {
    const Real fq = n[k] - c.iso;
    const bool active = ((fq < Real(0)) != below) & (fq == fq);  // a NaN end is never active
    const Real cut = f / (f - fq) * h[k / 2];
    tmin = (active & (cut < tmin)) ? cut : tmin;
  }
  const Real length = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  const bool usable = (length > Real(kWarpMinGradient)) & (length < inf);
  const Real safe_length = usable ? length : Real(1);
  const Real d = std::fabs(f) / safe_length;
  const Real dd = d < tmin ? d : tmin;
  WarpPoint<Real> w;
  w.gradient_length = length;
  Real sigma = (usable & (dd < c.distance)) ? c.distance - dd : Real(0);
  // (No deficit: the signed zero the division would give, without it.)
  const Real side = below ? -c.fraction : c.fraction;
  const Real s = sigma > Real(0) ? side * sigma / safe_length : (below ? -Real(0) : Real(0));
  Real over = Real(1);  // the largest |move_k| / cap_k, when above 1
  for (int a = 0; a < 3; ++a) {
    const Real m = std::fabs(s * g[a]);
    const Real r = m / c.cap[a];
    over = ((m > c.cap[a]) & (r > over)) ? r : over;  // m <= cap: r <= 1 (and a NaN m changes nothing)
  }
  const Real scale = over > Real(1) ? Real(1) / over : Real(1);
  sigma = sigma * scale;
  w.sigma = sigma;
  for (int a = 0; a < 3; ++a) {
    const Real m = usable ? s * g[a] * scale : Real(0);  // 0 * NaN would be NaN
    w.move[a] = m < lo[a] ? lo[a] : (m > hi[a] ? hi[a] : m);
  }
  return w;
}

// The cut parameter of an active edge under the warp (before the gain), from its end
// values f0, f1, its spacing h, its ends' warp and its plain cut t_plain (clamped; kept
// when neither end moves, and where the warp's arithmetic fails on infinite samples).
template <class Real>
inline Real warp_cut(Real f0, Real f1, Real iso, Real h, Real sigma0, Real sigma1, Real length0, Real length1,
                     Real t_plain) {
  const Real a0 = std::fabs(f0 - iso), a1 = std::fabs(f1 - iso);
  const Real slope = std::fabs(f1 - f0) / h;
  const Real g01 = length0 > length1 ? length0 : length1;
  const Real G = g01 > slope ? g01 : slope;
  const Real t = (a0 + sigma0 * G) / ((a0 + a1) + (sigma0 + sigma1) * G);
  const bool moved = (sigma0 + sigma1) > Real(0);
  const Real clamped = t < Real(kCutMargin) ? Real(kCutMargin) : (t > Real(1.0 - kCutMargin) ? Real(1.0 - kCutMargin) : t);
  return (moved & (t == t)) ? clamped : t_plain;
}

}  // namespace eg
