// Macet's original edge transformations (Dietrich et al., TVCG 15(1), 2009) — OUR
// RECONSTRUCTION. That paper is not available to us; this follows what the Edge Groups
// paper and the Macet abstract say (docs/paper_notes.md §5): move
// each active edge before cutting it, then cut the moved segment on the original
// field.
//
//  1. Gradient transformation: the end nearest the isosurface (by its linear distance
//     |f - iso| / |grad f|) moves along the field's normal, away from the surface and
//     keeping its side, until it is `strength` half-cells from the surface (moves above
//     max_move cells are shortened to max_move).
//  2. Tangential transformation: both ends move within the tangent plane, removing
//     `strength` of the edge's tangential component, so the segment turns toward the
//     surface normal and its cut point toward the foot of the perpendicular.
//  3. The vertex is the root of the trilinear interpolant of the original field on the
//     moved segment (bisection, a fixed number of steps: bit-reproducible), displaced by
//     the Perlin gain when one is set (Macet + Displ).
//
// Limiting conditions: the moved ends are clamped into the cells around the edge (so
// the stencil is fixed: the edge's samples and their neighbours, a one-sample halo);
// a moved segment that no longer brackets the isovalue is retried with half, then a
// quarter of the moves (each retry counted as a shortened move), and finally the
// untransformed cut point is kept; end gradients that disagree (cosine below
// kMinGradientAgreement) or vanish keep the cut point too. Like every cut policy, the result depends only on
// the edge and its stencil, so the mesh stays welded and crack-free.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"

namespace eg {

// End gradients whose directions differ by more than about 84 degrees mean the field
// is not locally linear across the edge: the transformation is not trusted there.
inline constexpr double kMinGradientAgreement = 0.1;

// The trilinear interpolant of the samples at a point given in grid index units,
// clamped to the grid.
template <class Field>
double trilinear(const Field& f, const double q[3]) {
  const Dims d = f.dims();
  std::int64_t i0[3];
  double w[3];
  for (int a = 0; a < 3; ++a) {
    const double c = std::clamp(q[a], 0.0, double(d[a] - 1));
    i0[a] = std::min<std::int64_t>(std::int64_t(std::floor(c)), std::max<std::int64_t>(0, d[a] - 2));
    w[a] = d[a] > 1 ? c - double(i0[a]) : 0.0;
  }
  auto at = [&](int dx, int dy, int dz) {
    const std::int64_t x = std::min(i0[0] + dx, d[0] - 1), y = std::min(i0[1] + dy, d[1] - 1),
                       z = std::min(i0[2] + dz, d[2] - 1);
    return f.value(x, y, z);
  };
  const double c00 = at(0, 0, 0) * (1 - w[0]) + at(1, 0, 0) * w[0];
  const double c10 = at(0, 1, 0) * (1 - w[0]) + at(1, 1, 0) * w[0];
  const double c01 = at(0, 0, 1) * (1 - w[0]) + at(1, 0, 1) * w[0];
  const double c11 = at(0, 1, 1) * (1 - w[0]) + at(1, 1, 1) * w[0];
  const double c0 = c00 * (1 - w[1]) + c10 * w[1], c1 = c01 * (1 - w[1]) + c11 * w[1];
  return c0 * (1 - w[2]) + c1 * w[2];
}

struct MacetTransformInput {
  const std::int64_t* p;  // lower end of the edge (grid index)
  int axis;
  double iso, f0, f1;     // the edge's end values
  double g0[3], g1[3];    // gradients at the ends, world units
  double strength, max_move;  // CutPolicy::strength, CutPolicy::max_move (cells)
  double gain;                // CutPolicy::gain: displaces the cut on the moved segment (0: none)
};

// Writes the transformed vertex (world units) to out and returns true, or returns false
// when every attempt failed a limiting condition (the caller keeps its cut point).
// `attempts_shortened` counts the halvings made.
template <class Field>
bool macet_transform(const Field& f, const MacetTransformInput& in, double out[3], std::size_t& attempts_shortened) {
  const Vec3 spacing = f.spacing(), origin = f.origin();
  const Dims dims = f.dims();
  // Work in index units, with the gradient converted to them (df/di = df/dx * h).
  double n[3], len0 = 0, len1 = 0, dot = 0, len = 0;
  for (int a = 0; a < 3; ++a) {
    const double a0 = in.g0[a] * spacing[a], a1 = in.g1[a] * spacing[a];
    len0 += a0 * a0, len1 += a1 * a1, dot += a0 * a1;
    n[a] = a0 + a1;
    len += n[a] * n[a];
  }
  len = std::sqrt(len);
  if (!(len > 1e-12) || !std::isfinite(len) || dot < kMinGradientAgreement * std::sqrt(len0 * len1)) return false;
  const double grad = 0.5 * len;  // |grad f| in index units (mean of the ends)
  for (double& c : n) c /= len;   // unit, toward increasing f

  double a[3] = {double(in.p[0]), double(in.p[1]), double(in.p[2])}, b[3] = {a[0], a[1], a[2]};
  b[in.axis] += 1.0;
  // The cells around the edge: along it [p, p+1], across it [p-1, p+1] inside the grid.
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = k == in.axis ? a[k] : std::max(0.0, a[k] - 1.0);
    hi[k] = k == in.axis ? b[k] : std::min(double(dims[k] - 1), a[k] + 1.0);
  }
  const bool near_is_0 = std::fabs(in.f0 - in.iso) <= std::fabs(in.f1 - in.iso);
  const double f_near = near_is_0 ? in.f0 : in.f1;
  const double dist = std::fabs(f_near - in.iso) / grad;  // linear distance to the surface, cells
  const double away = f_near >= in.iso ? 1.0 : -1.0;        // along +n raises f
  double w[3], wn = 0;  // the edge's tangential component
  for (int k = 0; k < 3; ++k) w[k] = b[k] - a[k];
  for (int k = 0; k < 3; ++k) wn += w[k] * n[k];
  for (int k = 0; k < 3; ++k) w[k] -= wn * n[k];

  for (int attempt = 0; attempt < 3; ++attempt) {
    const double s = in.strength / double(1 << attempt);
    const double push = std::min(std::max(0.0, 0.5 * s - dist), in.max_move / double(1 << attempt));
    double a2[3], b2[3];
    for (int k = 0; k < 3; ++k) {
      a2[k] = a[k] + 0.5 * s * w[k];
      b2[k] = b[k] - 0.5 * s * w[k];
      (near_is_0 ? a2 : b2)[k] += away * push * n[k];
    }
    for (int k = 0; k < 3; ++k) {  // the stencil stays fixed: clamp into the cells around the edge
      a2[k] = std::clamp(a2[k], lo[k], hi[k]);
      b2[k] = std::clamp(b2[k], lo[k], hi[k]);
    }
    double fa = trilinear(f, a2) - in.iso, fb = trilinear(f, b2) - in.iso;
    if (std::isfinite(fa) && std::isfinite(fb) && (fa < 0) != (fb < 0)) {
      double t0 = 0, t1 = 1;  // bisection: fa and fb keep opposite signs
      for (int step = 0; step < 40; ++step) {
        const double tm = 0.5 * (t0 + t1);
        double q[3];
        for (int k = 0; k < 3; ++k) q[k] = a2[k] + tm * (b2[k] - a2[k]);
        const double fm = trilinear(f, q) - in.iso;
        if ((fm < 0) == (fa < 0)) t0 = tm, fa = fm;
        else t1 = tm;
      }
      double t = 0.5 * (t0 + t1);
      if (in.gain > 0) t = clamp_cut(perlin_gain(in.gain, t));
      for (int k = 0; k < 3; ++k) out[k] = origin[k] + (a2[k] + t * (b2[k] - a2[k])) * spacing[k];
      return true;
    }
    ++attempts_shortened;
  }
  return false;
}

}  // namespace eg
