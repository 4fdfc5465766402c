#include "engine/quality.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "engine/mesh_check.h"

namespace eg {

double radius_ratio(const Point3d& p, const Point3d& q, const Point3d& r) noexcept {
  auto distance = [](const Point3d& u, const Point3d& v) {
    const double dx = u[0] - v[0], dy = u[1] - v[1], dz = u[2] - v[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  return radius_ratio_from_sides(distance(q, r), distance(r, p), distance(p, q));
}

double radius_ratio(const float* a, const float* b, const float* c) noexcept {
  return radius_ratio(Point3d{a[0], a[1], a[2]}, Point3d{b[0], b[1], b[2]}, Point3d{c[0], c[1], c[2]});
}

// Degenerate is tested squared, with no square root: (2 area)^2 <= 1e-24 (longest side)^4
// (no under- or overflow from float inputs).
TriangleShape triangle_shape(const float* p, const float* q, const float* r) noexcept {
  auto squared = [](const float* u, const float* v) {
    const double dx = double(u[0]) - v[0], dy = double(u[1]) - v[1], dz = double(u[2]) - v[2];
    return dx * dx + dy * dy + dz * dz;
  };
  const double a2 = squared(q, r), b2 = squared(r, p), c2 = squared(p, q);
  const double u[3] = {double(q[0]) - p[0], double(q[1]) - p[1], double(q[2]) - p[2]};
  const double v[3] = {double(r[0]) - p[0], double(r[1]) - p[1], double(r[2]) - p[2]};
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double twice_area2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const double longest2 = std::max({a2, b2, c2});
  return {radius_ratio_from_sides(std::sqrt(a2), std::sqrt(b2), std::sqrt(c2)),
          !(twice_area2 > 1e-24 * longest2 * longest2)};
}

std::vector<double> triangle_qualities(const Mesh& mesh) {
  check_mesh(mesh, "measure_quality");
  std::vector<double> q(mesh.triangle_count());
  const float* p = mesh.positions.data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, q.size(), 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f != r.end(); ++f) {
      const std::uint32_t* t = mesh.triangles.data() + 3 * f;
      q[f] = radius_ratio(p + 3 * std::size_t(t[0]), p + 3 * std::size_t(t[1]), p + 3 * std::size_t(t[2]));
    }
  });
  return q;
}

}  // namespace eg
