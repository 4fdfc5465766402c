#include "engine/group_bounds.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "edgegroups/edgegroups.h"
#include "engine/vec3.h"
#include "engine/cube.h"
#include "engine/edge_groups.h"
#include "engine/quality.h"

namespace eg {

namespace {

using Vec = Vec3;
using vec::cross;
using vec::dot;
using vec::sub;

// The three edges of a cube group's representative, as start points, directions and midpoints.
struct CubeFamily {
  std::array<Vec, 3> start, dir, mid;
};

CubeFamily family_of(int group) {
  const EdgeTriple edges = group_representative(group);  // validates the group
  CubeFamily f;
  for (int i = 0; i < 3; ++i) {
    const auto& a = cube::kCorner[cube::kEdgeCorners[edges[i]][0]];
    const auto& b = cube::kCorner[cube::kEdgeCorners[edges[i]][1]];
    for (int k = 0; k < 3; ++k) {
      f.start[i][k] = a[k];
      f.dir[i][k] = b[k] - a[k];
      f.mid[i][k] = 0.5 * (a[k] + b[k]);
    }
  }
  return f;
}

std::array<Vec, 3> cut_points(const std::array<Vec, 3>& start, const std::array<Vec, 3>& dir, const Vec& t) {
  std::array<Vec, 3> c;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) c[i][k] = start[i][k] + t[i] * dir[i][k];
  return c;
}

std::optional<Triangle3d> cube_triangle(const CubeFamily& f, const Vec& t, bool transformed) {
  const std::array<Vec, 3> c = cut_points(f.start, f.dir, t);
  if (!transformed) return c;
  Vec n = cross(sub(c[1], c[0]), sub(c[2], c[0]));
  const double length = std::sqrt(dot(n, n));
  // Collinear cut points span no plane. Near them the normal is ill-conditioned (relative
  // error ~1e-16 / length), so stop at 1e-9: still close enough to reach the suprema that
  // lie on this boundary (group 2's maximum, docs/edge_groups.md) to ~1e-9.
  if (!(length > 1e-9)) return std::nullopt;
  for (double& x : n) x /= length;
  std::array<Vec, 3> v;
  for (int i = 0; i < 3; ++i) {
    const double height = dot(sub(f.mid[i], c[i]), n);
    for (int k = 0; k < 3; ++k) v[i][k] = f.mid[i][k] - height * n[k];
  }
  return v;
}

TriangleFamilyFn cube_family(int group, bool transformed) {
  const CubeFamily f = family_of(group);
  return [f, transformed](const Vec& t) { return cube_triangle(f, t, transformed); };
}

// The radius ratio of the family's triangle at t, NaN where there is none.
using QualityFn = std::function<double(const Vec&)>;

QualityFn quality_of(const TriangleFamilyFn& family) {
  return [&family](const Vec& t) {
    const std::optional<Triangle3d> tri = family(t);
    return tri ? radius_ratio((*tri)[0], (*tri)[1], (*tri)[2]) : std::numeric_limits<double>::quiet_NaN();
  };
}

Vec clamp_box(Vec t) {
  for (double& x : t) x = std::clamp(x, 0.0, 1.0);
  return t;
}

// Nelder-Mead on g(clamp(t)): clamping keeps the search in [0, 1]^3 and lets it settle on
// the faces, where most extrema of these families lie. NaN counts as +infinity.
template <class F>
QualityExtremum nelder_mead(const F& g, Vec start, double step) {
  const auto value = [&](const Vec& t) {
    const double v = g(clamp_box(t));
    return std::isnan(v) ? std::numeric_limits<double>::infinity() : v;
  };
  std::array<Vec, 4> x;
  std::array<double, 4> fx;
  for (int restart = 0; restart < 3; ++restart) {  // restarts undo premature collapse
    for (int i = 0; i < 4; ++i) {
      x[i] = start;
      if (i > 0) x[i][i - 1] += start[i - 1] + step <= 1.0 ? step : -step;
      fx[i] = value(x[i]);
    }
    for (int iteration = 0; iteration < 500; ++iteration) {
      std::array<int, 4> order = {0, 1, 2, 3};
      std::sort(order.begin(), order.end(), [&](int a, int b) { return fx[a] < fx[b]; });
      const int best = order[0], worst = order[3], second = order[2];
      double size = 0.0;
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) size = std::max(size, std::abs(x[i][k] - x[best][k]));
      if (size < 1e-11) break;
      Vec centre{};
      for (int i = 0; i < 4; ++i)
        if (i != worst)
          for (int k = 0; k < 3; ++k) centre[k] += x[i][k] / 3.0;
      const auto along = [&](double s) {
        Vec p;
        for (int k = 0; k < 3; ++k) p[k] = centre[k] + s * (x[worst][k] - centre[k]);
        return p;
      };
      const Vec reflected = along(-1.0);
      const double fr = value(reflected);
      if (fr < fx[best]) {
        const Vec expanded = along(-2.0);
        const double fe = value(expanded);
        if (fe < fr) x[worst] = expanded, fx[worst] = fe;
        else x[worst] = reflected, fx[worst] = fr;
      } else if (fr < fx[second]) {
        x[worst] = reflected, fx[worst] = fr;
      } else {
        const Vec contracted = fr < fx[worst] ? along(-0.5) : along(0.5);
        const double fc = value(contracted);
        if (fc < std::min(fr, fx[worst])) {
          x[worst] = contracted, fx[worst] = fc;
        } else {  // shrink toward the best vertex
          for (int i = 0; i < 4; ++i) {
            if (i == best) continue;
            for (int k = 0; k < 3; ++k) x[i][k] = x[best][k] + 0.5 * (x[i][k] - x[best][k]);
            fx[i] = value(x[i]);
          }
        }
      }
    }
    const int best = static_cast<int>(std::min_element(fx.begin(), fx.end()) - fx.begin());
    start = clamp_box(x[best]);
    step = std::max(step * 0.25, 1e-4);
  }
  return {value(start), start};
}

// What one slice t_0 = const of the sample grid contributes.
struct SliceTally {
  std::size_t valid = 0;
  double sum = 0.0;
  std::array<std::size_t, 20> bins{};
  std::array<std::size_t, 3> below{};  // q < 0.05, 0.1, 0.2
  QualityExtremum lowest{std::numeric_limits<double>::infinity(), {}};
  QualityExtremum highest{-std::numeric_limits<double>::infinity(), {}};
};

constexpr std::array<double, 3> kThresholds = {0.05, 0.1, 0.2};

SliceTally tally_slice(const QualityFn& quality, int n, int i) {
  SliceTally s;
  const double h = 1.0 / n;
  for (int j = 0; j < n; ++j)
    for (int k = 0; k < n; ++k) {
      const Vec t = {(i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h};
      const double q = quality(t);
      if (std::isnan(q)) continue;
      ++s.valid;
      s.sum += q;
      ++s.bins[histogram_bin(q)];
      for (int b = 0; b < 3; ++b) s.below[b] += q < kThresholds[b];
      if (q < s.lowest.q) s.lowest = {q, t};
      if (q > s.highest.q) s.highest = {q, t};
    }
  return s;
}

// The best few slice extrema and the box corners are the seeds of the local search.
template <class Better>
std::vector<QualityExtremum> seeds(const std::vector<SliceTally>& slices, const QualityFn& quality,
                                   bool lowest, Better better) {
  std::vector<QualityExtremum> out;
  for (const auto& s : slices) out.push_back(lowest ? s.lowest : s.highest);
  for (int corner = 0; corner < 8; ++corner) {
    const Vec t = {double(corner & 1), double((corner >> 1) & 1), double((corner >> 2) & 1)};
    const double q = quality(t);
    if (!std::isnan(q)) out.push_back({q, t});
  }
  std::stable_sort(out.begin(), out.end(), better);
  if (out.size() > 8) out.resize(8);
  return out;
}

}  // namespace

TriangleFamilyFn cut_point_family(const std::array<Point3d, 3>& start, const std::array<Point3d, 3>& end) {
  std::array<Vec, 3> dir;
  for (int i = 0; i < 3; ++i) dir[i] = sub(end[i], start[i]);
  return [start, dir](const Vec& t) -> std::optional<Triangle3d> { return cut_points(start, dir, t); };
}

GroupStats triangle_family_bounds(const TriangleFamilyFn& family, int samples_per_axis, GroupExtrema* where) {
  if (samples_per_axis < 2 || samples_per_axis > 1000)
    throw Error(ErrorCode::InvalidArgument,
                "samples per axis must be in 2..1000, not " + std::to_string(samples_per_axis));
  const QualityFn q = quality_of(family);
  const int n = samples_per_axis;

  // One tally per slice, combined in slice order: the sums do not depend on threads.
  std::vector<SliceTally> slices(n);
  tbb::parallel_for(tbb::blocked_range<int>(0, n), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) slices[i] = tally_slice(q, n, i);
  });
  SliceTally all;
  for (const auto& s : slices) {
    all.valid += s.valid;
    all.sum += s.sum;
    for (int b = 0; b < 20; ++b) all.bins[b] += s.bins[b];
    for (int b = 0; b < 3; ++b) all.below[b] += s.below[b];
  }
  if (all.valid == 0) throw Error(ErrorCode::Internal, "no valid sample for a triangle family");

  const double step = 2.0 / n;
  QualityExtremum lo{std::numeric_limits<double>::infinity(), {}};
  for (const auto& seed : seeds(slices, q, true, [](const auto& a, const auto& b) { return a.q < b.q; })) {
    if (seed.q < lo.q) lo = seed;
    const QualityExtremum refined = nelder_mead(q, seed.t, step);
    if (refined.q < lo.q) lo = refined;
  }
  QualityExtremum hi{-std::numeric_limits<double>::infinity(), {}};
  const auto negated = [&](const Vec& t) { return -q(t); };
  for (const auto& seed : seeds(slices, q, false, [](const auto& a, const auto& b) { return a.q > b.q; })) {
    if (seed.q > hi.q) hi = seed;
    const QualityExtremum refined = nelder_mead(negated, seed.t, step);
    if (-refined.q > hi.q) hi = {-refined.q, refined.t};
  }
  if (where) *where = {lo, hi};

  GroupStats stats;
  stats.min = lo.q;
  stats.max = hi.q;
  const double count = static_cast<double>(all.valid);
  stats.mean = all.sum / count;
  stats.below_0_05 = all.below[0] / count;
  stats.below_0_1 = all.below[1] / count;
  stats.below_0_2 = all.below[2] / count;
  for (int b = 0; b < 20; ++b) stats.histogram[b] = all.bins[b] / count;
  return stats;
}

double group_triangle_quality(int group, const std::array<double, 3>& t, bool transformed) {
  const TriangleFamilyFn family = cube_family(group, transformed);
  return quality_of(family)(t);
}

GroupStats group_bounds(int group, bool transformed, int samples_per_axis, GroupExtrema* where) {
  GroupStats stats = triangle_family_bounds(cube_family(group, transformed), samples_per_axis, where);
  stats.group = group;
  return stats;
}

std::vector<GroupStats> cube_group_bounds(bool transformed, int samples_per_axis) {
  std::vector<GroupStats> out;
  for (int g = 0; g < kEdgeGroupCount; ++g) out.push_back(group_bounds(g, transformed, samples_per_axis));
  return out;
}

}  // namespace eg
