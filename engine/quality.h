// Triangle quality: the radius ratio and the zero-area test, for one triangle. The
// public entry points are eg::radius_ratio and eg::measure_quality (edgegroups.h); every
// other code that rates a triangle (the dynamic table, the repair pass, the tallies of
// engine/quality_tally.h) uses these.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

using Point3d = std::array<double, 3>;

// Radius ratio q = (b+c-a)(c+a-b)(a+b-c)/(abc) of the triangle (p, q, r), clamped to
// [0, 1]; 0 for a triangle with a zero-length side.
double radius_ratio(const Point3d& p, const Point3d& q, const Point3d& r) noexcept;

// The same from the side lengths (callers that reuse sides, e.g. when comparing the
// triangulations of one polygon, skip the square roots).
inline double radius_ratio_from_sides(double a, double b, double c) noexcept {
  if (!(a > 0 && b > 0 && c > 0)) return 0.0;
  const double ratio = (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c);
  return ratio > 0 ? (ratio < 1.0 ? ratio : 1.0) : 0.0;  // rounding can leave [0, 1]; NaN -> 0
}

// Index of the 20-bin histogram over [0, 1] that holds q (q = 1 goes in the last bin).
inline int histogram_bin(double q) noexcept {
  int b = static_cast<int>(q * 20.0);
  return b < 0 ? 0 : (b > 19 ? 19 : b);
}

// Both measures of one triangle from one computation of its sides.
struct TriangleShape {
  double quality;   // radius ratio
  bool degenerate;  // zero area up to rounding: 2 * area <= 1e-12 * (longest side)^2 (NaN: degenerate)
};
TriangleShape triangle_shape(const float* a, const float* b, const float* c) noexcept;

// Radius ratio of every triangle of the mesh, in triangle order (parallel).
std::vector<double> triangle_qualities(const Mesh& mesh);

}  // namespace eg
