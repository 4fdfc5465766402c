// Small vector helpers on eg::Vec3 (std::array<double, 3>) for the geometry of the
// analysis code (edge-group bounds, tetrahedral lattices). The kernels' hot loops keep
// their own unrolled arithmetic.
#pragma once

#include <cmath>

#include "edgegroups/edgegroups.h"

namespace eg::vec {

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double distance(const Vec3& a, const Vec3& b) { return std::sqrt(dot(sub(a, b), sub(a, b))); }
// The determinant of the matrix with rows a, b, c.
inline double det3(const Vec3& a, const Vec3& b, const Vec3& c) { return dot(a, cross(b, c)); }

}  // namespace eg::vec
