// The vertex of one active grid edge, placed by a cut policy (engine/cut_policy.h).
// One rule for every caller — the Marching Cubes kernel (a row of edges at a time), the
// repair pass's candidates, bricks of an out-of-core run — so that all of them put the
// vertex of an edge at the same position, bit for bit:
//
//   1. the caller gathers the edge's samples (EdgeSamples: its two end values and, when
//      the policy needs them, the central-difference gradients at its ends) in the
//      placement precision of the voxel type (PlacementReal: float where every sample is
//      exact in float, double otherwise), with the one gradient rule below;
//   2. place_on_edge turns them into the vertex's offset from the edge's lower end, in
//      world units (the cut, the gain, Macet's projection, the clamp into the cells
//      around the edge) and its normal;
//   3. the position is origin + p * spacing (in double) + that offset, as float.
//
// Only +, -, *, / and sqrt are used, and the engine is compiled without contraction into
// fused multiply-adds (-ffp-contract=off), so the scalar and the vectorized loops, and
// every CPU, give the same bits.
//
// A Field (for place_vertex, the scalar entry point) is any type with, in global grid
// coordinates:
//   double value(std::int64_t x, std::int64_t y, std::int64_t z) const;
//   Dims dims() const;     // the whole grid's size (boundary rule of the gradients)
//   Vec3 spacing() const;
//   Vec3 origin() const;
// A vertex reads its edge's two samples and, for normals and Macet, their
// central-difference neighbours: a brick needs a halo of one sample (placement_halo,
// engine/cut_policy.h). Under Macet::Warp each end also carries its grid point's warp
// (engine/macet_warp.h), computed once per point from the same neighbours.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"
#include "engine/macet_transform.h"
#include "engine/macet_warp.h"

namespace eg {

// The precision vertices of voxel type T are placed in.
template <class T>
using PlacementReal = std::conditional_t<(sizeof(T) <= 2 || std::is_same_v<T, float>), float, double>;

// Whether vertices of voxel type t are placed in float (else double).
inline bool places_in_float(VoxelType t) noexcept {
  return voxel_size(t) <= 2 || t == VoxelType::Float32;
}

// What a vertex depends on, gathered by the caller.
template <class Real>
struct EdgeSamples {
  Real f0 = 0, f1 = 0;              // values at the lower and the upper end
  Real g0[3] = {0, 0, 0}, g1[3] = {0, 0, 0};  // gradients there (world units), when needed
};

// One component of the central-difference gradient: the difference of the samples at
// the neighbours lo and hi along an axis, over `span` = (hi - lo) * spacing (0 on a grid
// of one sample: no gradient). One-sided on the grid boundary (span = spacing).
template <class Real>
inline Real gradient_component(Real v_lo, Real v_hi, Real span) {
  return span > Real(0) ? (v_hi - v_lo) / span : Real(0);
}

// The geometry of one edge's cells, relative to its lower end (world units): spacing h,
// and the box the projection's vertex is clamped into (the cells around the edge,
// inside the grid).
template <class Real>
struct EdgeFrame {
  Real h[3];
  Real lo[3], hi[3];
};

template <class Real>
EdgeFrame<Real> edge_frame(const Vec3& spacing, const Dims& grid, const std::int64_t p[3], int axis) {
  EdgeFrame<Real> f;
  for (int a = 0; a < 3; ++a) {
    f.h[a] = Real(spacing[a]);
    f.lo[a] = a == axis || p[a] == 0 ? Real(0) : -Real(spacing[a]);
    f.hi[a] = a == axis ? Real(spacing[a]) : (p[a] + 1 < grid[a] ? Real(spacing[a]) : Real(0));
  }
  return f;
}

// Perlin's bias exponent e for the float gain (pow_unit below), computed once per rule:
// e = hi + lo with hi of 20 significant bits, so that hi k is exact in float for the
// binary exponent k of the argument (|k| <= 15, 4 bits) and its integer part splits off
// exactly (Cody & Waite's reduction). Without the split, e (k + log2 m) is rounded at its
// own size (up to 4.6 for the paper's g = 0.3 on a cut at kCutMargin): 2.9 ulps of the
// gain at g = 0.3 instead of 1.4 (tests/test_cut_policy.cpp).
struct SplitExponent {
  float whole = 1, hi = 1, lo = 0;  // float(e), and e = hi + lo to about 2^-44 e
};

inline SplitExponent split_exponent(double e) {
  int binary = 0;
  const double fraction = std::frexp(e, &binary);  // e = fraction 2^binary, fraction in [1/2, 1)
  const double hi = std::ldexp(std::nearbyint(std::ldexp(fraction, 20)), binary - 20);
  return {float(e), float(hi), float(e - hi)};
}

// The cut policy with its constants in the placement precision.
template <class Real>
struct PlacementRule {
  explicit PlacementRule(const CutPolicy& c)
      : cut(c), gain_exponent(c.gain > 0 ? std::log(1.0 - c.gain) / std::log(0.5) : 1.0),
        gain_split(split_exponent(gain_exponent)), strength(Real(c.strength)), max_move(Real(c.max_move)),
        target(Real(c.target)) {}
  CutPolicy cut;
  double gain_exponent;     // Perlin's bias exponent ln(1 - g) / ln(0.5)
  SplitExponent gain_split;  // the same, as the float gain takes it
  Real strength, max_move, target;
  bool needs_gradients(bool want_normal) const { return want_normal || cut.macet != Macet::None; }
  // The exponent in the form fast_gain takes in precision Real (gained_cut).
  auto gain_power() const {
    if constexpr (std::is_same_v<Real, float>)
      return gain_split;
    else
      return gain_exponent;
  }
};

// x = m 2^k with m in [sqrt(1/2), sqrt(2)) for x in [2^-15, 1], by exact scalings by
// powers of two (at most 15 doublings): the argument reduction of both pow_unit.
template <class Real>
inline void split_unit(Real x, Real& m, Real& k) {
  m = x, k = 0;
  auto up = [&](Real step, Real scale) {
    const bool take = m * scale < Real(1.4142135623730951);  // still below sqrt(2) (so m was below sqrt(1/2))
    m = take ? m * scale : m;
    k = take ? k - step : k;
  };
  up(Real(8), Real(256)), up(Real(4), Real(16)), up(Real(2), Real(4)), up(Real(1), Real(2));
}

// p 2^-n for an integer n >= 0, by its binary digits, in exact scalings: 0 from n = 128
// on in double, from n = 64 on in float (a cut's gain is clamped to kCutMargin long before).
template <class Real>
inline Real times_power_of_half(Real p, Real n) {
  Real left = n;
  auto down = [&](Real b, Real scale) {
    const bool take = left >= b;
    p = take ? p * scale : p;
    left = take ? left - b : left;
  };
  if constexpr (sizeof(Real) == 8) down(64.0, 5.421010862427522e-20);
  down(Real(32), Real(2.3283064365386963e-10)), down(Real(16), Real(1.52587890625e-05));
  down(Real(8), Real(0.00390625)), down(Real(4), Real(0.0625)), down(Real(2), Real(0.25)), down(Real(1), Real(0.5));
  return left > 0 ? Real(0) : p;
}

// x^e for x in [2^-10, 1] and e > 0, to about 1e-12 relative (0 below 2^-127):
// exp2(e log2 x) with log2 from the series of atanh and exp2 from a Taylor polynomial,
// the powers of two applied by exact scalings. Only +, -, *, / and selects, so it
// vectorizes, and the same result on every CPU (the C library's pow picks FMA variants
// at run time). Checked against std::pow by tests/test_cut_policy.cpp.
inline double pow_unit(double x, double e) {
  double m, k;
  split_unit(x, m, k);
  const double u = (m - 1.0) / (m + 1.0), u2 = u * u;
  // ln m = 2 atanh u = 2 (u + u^3/3 + u^5/5 + ...), |u| < 0.1716
  const double ln_m =
      2.0 * u * (1.0 + u2 * (1.0 / 3 + u2 * (1.0 / 5 + u2 * (1.0 / 7 + u2 * (1.0 / 9 + u2 * (1.0 / 11 + u2 * (1.0 / 13)))))));
  const double y = e * (k + ln_m * 1.4426950408889634);  // e log2 x, <= 0
  // 2^y = 2^n e^f with n = y rounded to an integer (the sum with 1.5 2^52 rounds it),
  // |f| <= ln2 / 2.
  const double n = (y + 6755399441055744.0) - 6755399441055744.0;
  const double f = (y - n) * 0.6931471805599453;
  double p = 1.0 / 3628800;
  p = p * f + 1.0 / 362880;
  p = p * f + 1.0 / 40320;
  p = p * f + 1.0 / 5040;
  p = p * f + 1.0 / 720;
  p = p * f + 1.0 / 120;
  p = p * f + 1.0 / 24;
  p = p * f + 1.0 / 6;
  p = p * f + 0.5;
  p = p * f + 1.0;
  p = p * f + 1.0;
  return times_power_of_half(p, -n);  // n <= 0
}

// x^e in float for x in [2^-15, 1] and e > 0, to a few float ulps (0 below 2^-63, where
// the gain's cut is clamped to kCutMargin anyway): the double pow_unit's method with the
// polynomials cut to float's 24 bits and the exponent split (SplitExponent), for the
// vertices placed in float, 8 lanes wide under AVX2. Only +, -, *, / and selects: the
// same bits on every CPU. tests/test_cut_policy.cpp checks it against std::pow in ulps.
//
// Degrees (|u| <= 3 - 2 sqrt 2 = 0.1716 after the reduction, |f| <= 1/2):
//   log2 m = (2 / ln 2) (u + u^3/3 + ... + u^9/9): the first term left out, (2 / ln 2)
//     u^11 / 11 < 1.1e-9, is below 0.02 ulp of x^e for e <= 1 (through u^7/7 it would be
//     4.3e-8: 0.5 ulp at e = 1);
//   2^f = sum (f ln 2)^i / i! to degree 7: the remainder, sqrt 2 (ln 2 / 2)^8 / 8!
//     = 7.3e-9, is below 0.1 ulp (degree 6 leaves 1.7e-7: 1.4 ulps).
// Against 7 and 11 terms in double.
inline float pow_unit(float x, const SplitExponent& e) {
  float m, k;
  split_unit(x, m, k);
  const float u = (m - 1.0f) / (m + 1.0f), u2 = u * u;
  // log2 m = (2 / ln 2) atanh u, the coefficients 2 / ((2j + 1) ln 2).
  const float log2_m =
      u * (2.88539008f + u2 * (0.961796694f + u2 * (0.577078016f + u2 * (0.412198583f + u2 * 0.320598898f))));
  // e log2 x = hi k + (lo k + e log2 m), the integer part of hi k taken off exactly: the
  // rest, |s| <= 1/2 + e/2, is rounded at its own size (the sum with 1.5 2^23 rounds to an
  // integer).
  const float hk = e.hi * k;  // exact: 20 + 4 significant bits
  const float n1 = (hk + 12582912.0f) - 12582912.0f;
  const float s = (hk - n1) + (e.lo * k + e.whole * log2_m);  // hk - n1 is exact
  const float n2 = (s + 12582912.0f) - 12582912.0f;
  const float f = s - n2;  // exact, |f| <= 1/2
  // 2^f, the coefficients (ln 2)^i / i!.
  float p = 1.52527336e-5f;
  p = p * f + 1.54035304e-4f;
  p = p * f + 1.33335581e-3f;
  p = p * f + 9.61812911e-3f;
  p = p * f + 5.55041087e-2f;
  p = p * f + 0.240226507f;
  p = p * f + 0.693147181f;
  p = p * f + 1.0f;
  return times_power_of_half(p, -(n1 + n2));  // n1 + n2 <= 0
}

// Perlin & Hoffert's gain (engine/cut_policy.h) from pow_unit of either precision.
template <class Real, class Power>
inline Real symmetric_gain(const Power& e, Real t) {
  const bool low = t < Real(0.5);
  const Real p = pow_unit(low ? Real(2) * t : Real(2) - Real(2) * t, e);
  return low ? Real(0.5) * p : Real(1) - Real(0.5) * p;
}

// Perlin & Hoffert's gain with exponent e = ln(1 - g) / ln(0.5) (engine/cut_policy.h).
inline double fast_gain(double e, double t) { return symmetric_gain(e, t); }

// fast_gain in float: Perlin & Hoffert's gain to a few float ulps.
inline float fast_gain(const SplitExponent& e, float t) { return symmetric_gain(e, t); }

// The plain cut parameter of an edge from f0 (t = 0) to f1 (t = 1), clamped to
// [kCutMargin, 1 - kCutMargin]. Infinite samples are beyond every isovalue: an edge from
// a finite to an infinite end is cut at its finite end, one between two infinite ends
// at its middle (so no position is ever NaN).
template <class Real>
inline Real plain_cut(Real f0, Real f1, Real iso) {
  Real t = (iso - f0) / (f1 - f0);
  if (!(t == t)) t = std::isinf(f1) ? Real(0.5) : Real(1);  // f0 infinite: inf / inf
  return std::clamp(t, Real(kCutMargin), Real(1.0 - kCutMargin));
}

// The cut parameter t displaced by the gain with exponent e (PlacementRule::gain_power:
// in the placement precision, float or double), clamped to [kCutMargin, 1 - kCutMargin]
// (exact in float). The one rule of every caller: the batch loop (place_edges) and the
// lattices (cut_parameter).
template <class Real, class Power>
inline Real gained_cut(const Power& e, Real t) {
  const Real g = fast_gain(e, t);
  const Real above = g < Real(kCutMargin) ? Real(kCutMargin) : g;  // clamp_value's selects
  return above > Real(1.0 - kCutMargin) ? Real(1.0 - kCutMargin) : above;
}

// The cut parameter of a policy: plain, then displaced by the gain when one is set.
template <class Real>
inline Real cut_parameter(Real t_plain, const PlacementRule<Real>& rule) {
  return rule.cut.gain > 0 ? gained_cut(rule.gain_power(), t_plain) : t_plain;
}

// A batch of edges in structure-of-arrays form, every vector in the edge's own frame:
// component 0 along the edge (axis a), 1 and 2 along the axes a + 1 and a + 2 (mod 3).
// The caller gathers the samples, the gradients when the rule needs them, the spacing
// and the clamp box of each edge's cells (relative to its lower end, world units);
// place_edges writes the rest. Edges of any axis, from any rows, share a batch.
template <class Real>
struct EdgeBatch {
  static constexpr std::size_t kSize = 256;  // edges per batch
  std::size_t count = 0;
  Real f0[kSize], f1[kSize];
  Real g0[3][kSize], g1[3][kSize];  // gradients at the lower and the upper end
  Real h[3][kSize];                 // spacing
  Real lo[3][kSize], hi[3][kSize];  // the cells around the edge (Macet's projection only)
  // The ends' warp (Macet::Warp only, engine/macet_warp.h): deficit, gradient length, move.
  Real sigma0[kSize], sigma1[kSize];
  Real length0[kSize], length1[kSize];
  Real move0[3][kSize], move1[3][kSize];
  // Outputs.
  Real offset[3][kSize];  // the vertex from the lower end
  Real normal[3][kSize];  // unit, along -grad f
  Real t_plain[kSize];
  double moved[kSize];  // the vertex's distance from its plain cut point, in cells (move_distances)
  // 0 or 1, as wide as Real (so the loops that set them vectorize with the rest).
  using Flag = std::conditional_t<sizeof(Real) == 4, std::int32_t, std::int64_t>;
  Flag flat[kSize], shortened[kSize];

  // Edge i's ends' warp, from grid axes to the edge's frame.
  void set_warp(std::size_t i, const WarpPoint<Real>& w0, const WarpPoint<Real>& w1, int axis) {
    sigma0[i] = w0.sigma, sigma1[i] = w1.sigma;
    length0[i] = w0.gradient_length, length1[i] = w1.gradient_length;
    for (int c = 0; c < 3; ++c) {
      const int a = (axis + c) % 3;
      move0[c][i] = w0.move[a], move1[c][i] = w1.move[a];
    }
  }

  // Edge i's spacing and cells, from the grid's, for an edge from p along axis.
  void set_frame(std::size_t i, const EdgeFrame<Real>& f, int axis) {
    for (int c = 0; c < 3; ++c) {
      const int a = (axis + c) % 3;
      h[c][i] = f.h[a], lo[c][i] = f.lo[a], hi[c][i] = f.hi[a];
    }
  }
};

// std::clamp by value (std::min and std::max return references, which keeps loops
// from being if-converted and vectorized).
template <class Real>
inline Real clamp_value(Real v, Real lo, Real hi) {
  const Real above = v < lo ? lo : v;
  return above > hi ? hi : above;
}

// Step 2 of the header for a batch of edges: the cut point (of the warped edge under
// Macet::Warp), displaced by the gain, and Macet's projection of the policy's target
// point onto the tangent plane there (the caller handles Macet::Transform). Each step is a loop over the batch without
// branches, so it vectorizes; a batch of one gives the same bits. The caller guarantees
// that exactly one of f0, f1 is below iso on every edge.
template <class Real>
[[gnu::always_inline]] inline void place_edges(EdgeBatch<Real>& b, Real iso, const PlacementRule<Real>& rule,
                                               bool want_normal) {
  const std::size_t n = b.count;
  const Real margin = Real(kCutMargin), upper = Real(1.0 - kCutMargin);
  Real* __restrict tp = b.t_plain;
  const Real* __restrict f0 = b.f0;
  const Real* __restrict f1 = b.f1;
  const Real* __restrict ha = b.h[0];
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    Real t = (iso - f0[i]) / (f1[i] - f0[i]);
    // Infinite samples are beyond every isovalue (plain_cut): no NaN.
    const bool f1_infinite = f1[i] - f1[i] != Real(0);
    t = t == t ? t : (f1_infinite ? Real(0.5) : Real(1));
    tp[i] = clamp_value(t, margin, upper);
  }
  Real t[EdgeBatch<Real>::kSize];
  const bool warp = rule.cut.macet == Macet::Warp;
  if (warp) {
    const Real* __restrict s0 = b.sigma0;
    const Real* __restrict s1 = b.sigma1;
    const Real* __restrict l0 = b.length0;
    const Real* __restrict l1 = b.length1;
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) t[i] = warp_cut(f0[i], f1[i], iso, ha[i], s0[i], s1[i], l0[i], l1[i], tp[i]);
  } else {
    for (std::size_t i = 0; i < n; ++i) t[i] = tp[i];
  }
  if (rule.cut.gain > 0) {
    const auto e = rule.gain_power();
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) t[i] = gained_cut(e, t[i]);
  }
  Real* __restrict oa = b.offset[0];
  Real* __restrict ob = b.offset[1];
  Real* __restrict oc = b.offset[2];
  auto* __restrict flat = b.flat;
  auto* __restrict shortened = b.shortened;
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    oa[i] = t[i] * ha[i];
    ob[i] = 0, oc[i] = 0;
    flat[i] = 0, shortened[i] = 0;
  }
  if (warp) {  // a' + t (b' - a') with a' = move0, b' = h e_a + move1, from the lower end
    const Real* __restrict m0a = b.move0[0];
    const Real* __restrict m0b = b.move0[1];
    const Real* __restrict m0c = b.move0[2];
    const Real* __restrict m1a = b.move1[0];
    const Real* __restrict m1b = b.move1[1];
    const Real* __restrict m1c = b.move1[2];
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) {
      oa[i] = m0a[i] + t[i] * ((ha[i] + m1a[i]) - m0a[i]);
      ob[i] = m0b[i] + t[i] * (m1b[i] - m0b[i]);
      oc[i] = m0c[i] + t[i] * (m1c[i] - m0c[i]);
    }
  }
  Real* __restrict na = b.normal[0];
  Real* __restrict nb = b.normal[1];
  Real* __restrict nc = b.normal[2];
  if (!want_normal && (rule.cut.macet == Macet::None || warp)) {
    for (std::size_t i = 0; i < n; ++i) na[i] = 0, nb[i] = 0, nc[i] = 0;
    return;
  }
  // -grad f at the cut point, interpolated from the ends (or, for the second estimate,
  // with the exact derivative along the edge); unit, or along the edge where flat (from
  // the above end toward the below end).
  const Real* __restrict g0a = b.g0[0];
  const Real* __restrict g0b = b.g0[1];
  const Real* __restrict g0c = b.g0[2];
  const Real* __restrict g1a = b.g1[0];
  const Real* __restrict g1b = b.g1[1];
  const Real* __restrict g1c = b.g1[2];
  if (rule.cut.normal == NormalEstimate::EdgeDerivative) {
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) na[i] = -(f1[i] - f0[i]) / ha[i];
  } else {
    _Pragma("omp simd")
    for (std::size_t i = 0; i < n; ++i) na[i] = -((Real(1) - t[i]) * g0a[i] + t[i] * g1a[i]);
  }
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    const Real s = Real(1) - t[i];
    const Real x = na[i];
    const Real y = -(s * g0b[i] + t[i] * g1b[i]);
    const Real z = -(s * g0c[i] + t[i] * g1c[i]);
    const Real l = std::sqrt(x * x + y * y + z * z);
    const bool is_flat = !((l > Real(1e-12)) & (l < std::numeric_limits<Real>::infinity()));  // & : no branch
    flat[i] = is_flat;
    const Real along = f0[i] < f1[i] ? Real(-1) : Real(1);
    na[i] = is_flat ? along : x / l;
    nb[i] = is_flat ? Real(0) : y / l;
    nc[i] = is_flat ? Real(0) : z / l;
  }
  if (rule.cut.macet != Macet::Projection) return;
  // Macet's projection (cut_policy.h, project_midpoint): the target point m = target h
  // along the edge, projected onto the tangent plane at the cut point c = t h, `strength`
  // of the way, at most max_move, kept in the cells around the edge. The move
  // (m - ((m - c) . n) n) - c has the part (m - c)(1 - n_a^2) along the edge and
  // -((m - c) n_a) n_b, -((m - c) n_a) n_c across it. A flat vertex stays at its cut point.
  const Real target = rule.target, max_move = rule.max_move, strength = rule.strength;
  const Real* __restrict loa = b.lo[0];
  const Real* __restrict lob = b.lo[1];
  const Real* __restrict loc = b.lo[2];
  const Real* __restrict hia = b.hi[0];
  const Real* __restrict hib = b.hi[1];
  const Real* __restrict hic = b.hi[2];
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    const Real m = target * ha[i], limit = max_move * ha[i];
    const Real c = oa[i];
    const Real d = (m - c) * na[i];
    const Real ma = (m - d * na[i]) - c, mb = -(d * nb[i]), mc = -(d * nc[i]);
    const Real mlen = std::sqrt(ma * ma + mb * mb + mc * mc);
    const bool is_short = (mlen > limit) & (flat[i] == 0);
    const Real scale = flat[i] ? Real(0) : strength * (is_short ? limit / mlen : Real(1));
    shortened[i] = is_short;
    oa[i] = clamp_value(c + scale * ma, loa[i], hia[i]);
    ob[i] = clamp_value(scale * mb, lob[i], hib[i]);
    oc[i] = clamp_value(scale * mc, loc[i], hic[i]);
  }
}

// place_edges for the kernel's batches, in the widest vector instructions the CPU has
// (engine/place_edge_batch.cpp): the same bits on every CPU. With `moves`, also
// move_distances (b.moved, what tally_vertex counts; a caller without statistics skips it).
void place_edge_batch(EdgeBatch<float>& b, float iso, const PlacementRule<float>& rule, bool want_normal,
                      bool moves = true);
void place_edge_batch(EdgeBatch<double>& b, double iso, const PlacementRule<double>& rule, bool want_normal,
                      bool moves = true);

// The distance of every vertex of a placed batch from its plain cut point, in cells,
// into b.moved (what tally_vertex counts); a loop that vectorizes.
template <class Real>
[[gnu::always_inline]] inline void move_distances(EdgeBatch<Real>& b) {
  const std::size_t n = b.count;
  const Real* __restrict tp = b.t_plain;
  const Real* __restrict oa = b.offset[0];
  const Real* __restrict ob = b.offset[1];
  const Real* __restrict oc = b.offset[2];
  const Real* __restrict ha = b.h[0];
  const Real* __restrict hb = b.h[1];
  const Real* __restrict hc = b.h[2];
  double* __restrict moved = b.moved;
  _Pragma("omp simd")
  for (std::size_t i = 0; i < n; ++i) {
    const double a = (double(oa[i]) - double(tp[i]) * double(ha[i])) / double(ha[i]);
    const double u = (double(ob[i]) - 0.0) / double(hb[i]), w = (double(oc[i]) - 0.0) / double(hc[i]);
    moved[i] = std::sqrt(((0.0 + a * a) + u * u) + w * w);
  }
}

// Tallies what the guards did for vertex i of a placed batch; `track_moves` adds the
// displacement from the plain cut point (b.moved; plain MC skips it).
template <class Real>
void tally_vertex(const EdgeBatch<Real>& b, std::size_t i, bool track_moves, ExtractStats& tally) {
  tally.flat_gradients += b.flat[i];
  tally.moves_shortened += b.shortened[i];
  if (!track_moves) return;
  if (b.moved[i] > 0) {
    ++tally.vertices_moved;
    tally.max_displacement = std::max(tally.max_displacement, b.moved[i]);
  }
}

// The end values and gradients of the edge from sample p along axis, from a Field.
template <class Real, class Field>
EdgeSamples<Real> field_samples(const Field& f, const std::int64_t p[3], int axis, bool gradients) {
  EdgeSamples<Real> s;
  std::int64_t q[3] = {p[0], p[1], p[2]};
  ++q[axis];
  s.f0 = Real(f.value(p[0], p[1], p[2]));
  s.f1 = Real(f.value(q[0], q[1], q[2]));
  if (!gradients) return s;
  const Dims n = f.dims();
  const Vec3 spacing = f.spacing();
  auto gradient = [&](const std::int64_t c[3], Real g[3]) {
    for (int a = 0; a < 3; ++a) {
      std::int64_t lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0], c[1], c[2]};
      if (c[a] > 0) --lo[a];
      if (c[a] + 1 < n[a]) ++hi[a];
      g[a] = gradient_component(Real(f.value(lo[0], lo[1], lo[2])), Real(f.value(hi[0], hi[1], hi[2])),
                                Real(double(hi[a] - lo[a]) * spacing[a]));
    }
  };
  gradient(p, s.g0);
  gradient(q, s.g1);
  return s;
}

// The warp of grid point c with gradient g (engine/macet_warp.h), from a Field: its axis
// neighbours (c itself where the grid ends, as the kernel's rows do).
template <class Real, class Field>
WarpPoint<Real> field_warp(const Field& f, const std::int64_t c[3], const Real (&g)[3], const WarpConstants<Real>& k) {
  const Dims n = f.dims();
  const Vec3 spacing = f.spacing();
  const Real inf = std::numeric_limits<Real>::infinity();
  Real nb[6], h[3], lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    std::int64_t m[3] = {c[0], c[1], c[2]}, u[3] = {c[0], c[1], c[2]};
    if (c[a] > 0) --m[a];
    if (c[a] + 1 < n[a]) ++u[a];
    nb[2 * a] = Real(f.value(m[0], m[1], m[2]));
    nb[2 * a + 1] = Real(f.value(u[0], u[1], u[2]));
    h[a] = Real(spacing[a]);
    lo[a] = c[a] == 0 ? Real(0) : -inf;
    hi[a] = c[a] + 1 == n[a] ? Real(0) : inf;
  }
  return warp_point(Real(f.value(c[0], c[1], c[2])), nb, g, h, lo, hi, k);
}

struct PlacedVertex {
  double position[3];
  double normal[3];  // unit; filled when asked for (or when the policy needed it)
};

// The vertex of the active edge from sample p to p + e_axis at isovalue iso, placed in
// precision Real (PlacementReal of the voxel type). Counts what the guards did in tally.
template <class Real, class Field>
PlacedVertex place_vertex(const Field& f, const std::int64_t p[3], int axis, double iso, const PlacementRule<Real>& rule,
                          bool want_normal, bool track_moves, ExtractStats& tally) {
  const Vec3 spacing = f.spacing(), origin = f.origin();
  const EdgeSamples<Real> s = field_samples<Real>(f, p, axis, rule.needs_gradients(want_normal));
  const EdgeFrame<Real> frame = edge_frame<Real>(spacing, f.dims(), p, axis);
  EdgeBatch<Real> b;  // a batch of one: the kernel's rule, bit for bit
  b.count = 1;
  b.f0[0] = s.f0, b.f1[0] = s.f1;
  for (int c = 0; c < 3; ++c) {
    const int a = (axis + c) % 3;
    b.g0[c][0] = s.g0[a], b.g1[c][0] = s.g1[a];
  }
  b.set_frame(0, frame, axis);
  if (rule.cut.macet == Macet::Warp) {
    const WarpConstants<Real> k = warp_constants<Real>(rule.cut, spacing, iso);
    std::int64_t q[3] = {p[0], p[1], p[2]};
    ++q[axis];
    b.set_warp(0, field_warp(f, p, s.g0, k), field_warp(f, q, s.g1, k), axis);
  }
  place_edge_batch(b, Real(iso), rule, want_normal);
  PlacedVertex out;
  for (int c = 0; c < 3; ++c) {
    const int a = (axis + c) % 3;
    out.position[a] = origin[a] + double(p[a]) * spacing[a] + double(b.offset[c][0]);
    out.normal[a] = double(b.normal[c][0]);
  }
  if (rule.cut.macet == Macet::Transform) {
    tally.flat_gradients += b.flat[0];
    if (b.flat[0]) return out;
    // Our reconstruction of Macet's edge transformations works in double on the field
    // (engine/macet_transform.h).
    MacetTransformInput in{p, axis, iso, double(s.f0), double(s.f1), {}, {}, rule.cut.strength, rule.cut.max_move,
                           rule.cut.gain};
    for (int a = 0; a < 3; ++a) in.g0[a] = double(s.g0[a]), in.g1[a] = double(s.g1[a]);
    double moved[3];
    std::size_t shortened = 0;
    if (macet_transform(f, in, moved, shortened))
      for (int a = 0; a < 3; ++a) out.position[a] = moved[a];
    tally.moves_shortened += shortened;
    if (track_moves) {  // the transform's move, measured as tally_vertex does
      double d2 = 0;
      for (int a = 0; a < 3; ++a) {
        const double plain = origin[a] + double(p[a]) * spacing[a] + (a == axis ? double(b.t_plain[0]) * spacing[a] : 0.0);
        d2 += ((out.position[a] - plain) / spacing[a]) * ((out.position[a] - plain) / spacing[a]);
      }
      if (d2 > 0) ++tally.vertices_moved, tally.max_displacement = std::max(tally.max_displacement, std::sqrt(d2));
    }
    return out;
  }
  tally_vertex(b, 0, track_moves, tally);
  return out;
}

}  // namespace eg
