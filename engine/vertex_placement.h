// The vertex of one active grid edge, placed by a cut policy (engine/cut_policy.h).
// One function for every caller — the Marching Cubes kernel, the repair pass's
// candidates, bricks of an out-of-core run — so that all of them put the vertex of an
// edge at the same position, bit for bit.
//
// A Field is any type with, in global grid coordinates:
//   double value(std::int64_t x, std::int64_t y, std::int64_t z) const;
//   Dims dims() const;     // the whole grid's size (boundary rule of the gradients)
//   Vec3 spacing() const;
//   Vec3 origin() const;
// A vertex reads its edge's two samples and, for normals and Macet, their
// central-difference neighbours: a brick needs a halo of one sample.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"
#include "engine/macet_transform.h"

namespace eg {

// Central differences in world units, one-sided on the grid boundary.
template <class Field>
void field_gradient(const Field& f, const std::int64_t p[3], double g[3]) {
  const Dims n = f.dims();
  const Vec3 spacing = f.spacing();
  for (int a = 0; a < 3; ++a) {
    std::int64_t lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
    if (p[a] > 0) --lo[a];
    if (p[a] + 1 < n[a]) ++hi[a];
    const double h = double(hi[a] - lo[a]) * spacing[a];
    g[a] = h > 0 ? (f.value(hi[0], hi[1], hi[2]) - f.value(lo[0], lo[1], lo[2])) / h : 0.0;
  }
}

// -grad f at the cut parameter t of the edge from sample p along axis, as a unit
// vector, by the given estimate (engine/cut_policy.h); false when the gradient vanishes
// or is not finite there. g0 and g1 receive the gradients at the edge's two ends.
template <class Field>
bool edge_unit_normal(const Field& f, const std::int64_t p[3], int axis, double t, double n[3], double g0[3],
                      double g1[3], NormalEstimate estimate = NormalEstimate::CentralDifferences) {
  std::int64_t q[3] = {p[0], p[1], p[2]};
  field_gradient(f, q, g0);
  q[axis] += 1;
  field_gradient(f, q, g1);
  for (int a = 0; a < 3; ++a) n[a] = -((1 - t) * g0[a] + t * g1[a]);
  if (estimate == NormalEstimate::EdgeDerivative)
    n[axis] = -(f.value(q[0], q[1], q[2]) - f.value(p[0], p[1], p[2])) / f.spacing()[axis];
  double len = 0;
  for (int a = 0; a < 3; ++a) len += n[a] * n[a];
  len = std::sqrt(len);
  if (!(len > 1e-12) || !std::isfinite(len)) return false;
  for (int a = 0; a < 3; ++a) n[a] /= len;
  return true;
}

struct PlacedVertex {
  double position[3];
  double normal[3];  // unit; filled when asked for (or when the policy needed it)
};

// The part of place_vertex that needs the normal: Macet's projection.
template <class Field>
void place_by_normal(const Field& f, const std::int64_t p[3], int axis, double iso, double f0, double f1, double t,
                     const CutPolicy& cut, PlacedVertex& out, ExtractStats& tally) {
  const Vec3 spacing = f.spacing(), origin = f.origin();
  double* n = out.normal;
  double* v = out.position;  // the cut point on entry
  MacetTransformInput in{p, axis, iso, f0, f1, {}, {}, cut.strength, cut.max_move, cut.gain};
  const bool has_normal = edge_unit_normal(f, p, axis, t, n, in.g0, in.g1, cut.normal);
  if (!has_normal) {
    ++tally.flat_gradients;
    n[0] = n[1] = n[2] = 0.0;
    n[axis] = f0 < f1 ? -1.0 : 1.0;  // flat field: point from the above end to the below end
  }
  if (cut.macet == Macet::Transform && has_normal) {
    double moved[3];
    if (macet_transform(f, in, moved, tally.moves_shortened))
      for (int a = 0; a < 3; ++a) v[a] = moved[a];
  }
  if (cut.macet == Macet::Projection && has_normal) {
    const double c[3] = {v[0], v[1], v[2]};
    double m[3];  // the edge's target point (its midpoint unless the policy says otherwise)
    for (int a = 0; a < 3; ++a) m[a] = origin[a] + double(p[a]) * spacing[a];
    m[axis] += cut.target * spacing[axis];
    tally.moves_shortened += project_midpoint(m, c, n, cut.max_move * spacing[axis], cut.strength, v);
    // Keep the vertex in the cells around its edge (and so inside the grid).
    const Dims dims = f.dims();
    for (int a = 0; a < 3; ++a) {
      const double index = double(p[a]);
      const double lo = a == axis ? index : std::max(0.0, index - 1);
      const double hi = a == axis ? index + 1 : std::min(double(dims[a] - 1), index + 1);
      v[a] = std::clamp(v[a], origin[a] + lo * spacing[a], origin[a] + hi * spacing[a]);
    }
  }
}

// The vertex of the active edge from sample p to p + e_axis at isovalue iso. Counts
// what the guards did in tally; `track_moves` adds the displacement bookkeeping
// (plain MC skips it).
template <class Field>
PlacedVertex place_vertex(const Field& f, const std::int64_t p[3], int axis, double iso, const CutPolicy& cut,
                          bool want_normal, bool track_moves, ExtractStats& tally) {
  const Vec3 spacing = f.spacing(), origin = f.origin();
  std::int64_t q[3] = {p[0], p[1], p[2]};
  ++q[axis];
  const double f0 = f.value(p[0], p[1], p[2]), f1 = f.value(q[0], q[1], q[2]);
  const double t_plain = linear_cut(f0, f1, iso);
  const double t = cut.gain > 0 ? clamp_cut(perlin_gain(cut.gain, t_plain)) : t_plain;
  PlacedVertex out;
  double* v = out.position;  // starts at the cut point, world units
  for (int a = 0; a < 3; ++a) v[a] = origin[a] + double(p[a]) * spacing[a];
  v[axis] += t * spacing[axis];
  if (want_normal || cut.macet != Macet::None) place_by_normal(f, p, axis, iso, f0, f1, t, cut, out, tally);
  if (!track_moves) return out;
  // Displacement from the plain cut point, in cells.
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double plain = origin[a] + (double(p[a]) + (a == axis ? t_plain : 0.0)) * spacing[a];
    d2 += ((v[a] - plain) / spacing[a]) * ((v[a] - plain) / spacing[a]);
  }
  if (d2 > 0) {
    ++tally.vertices_moved;
    tally.max_displacement = std::max(tally.max_displacement, std::sqrt(d2));
  }
  return out;
}

}  // namespace eg
