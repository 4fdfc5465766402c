#include "engine/vertex_values.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "engine/orientation.h"
#include "engine/trilinear.h"
#include "engine/voxel_dispatch.h"

namespace eg {
namespace {

constexpr double kOutsideTolerance = 1e-3;  // voxels, as the isovalue error's
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// Index coordinates of a position in the kernels' frame: (p - origin) / spacing.
struct FrameToIndex {
  Vec3 origin, spacing;
  Vec3 operator()(const float* p) const {
    Vec3 u;
    for (int a = 0; a < 3; ++a) u[a] = (double(p[a]) - origin[a]) / spacing[a];
    return u;
  }
};

// Fills out[0, count) and returns the lowest vertex index outside the grid (or kNone).
template <class Samples, class ToIndex>
std::size_t sample(const float* positions, std::size_t count, const Samples& s, const ToIndex& to_index, float* out) {
  double top[3];
  for (int a = 0; a < 3; ++a) top[a] = double(s.grid()[a] - 1);
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, count, 4096), kNone,
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t outside) {
        for (std::size_t v = r.begin(); v != r.end(); ++v) {
          double u[3];
          std::int64_t home[3];
          const Vec3 index = to_index(positions + 3 * v);
          for (int a = 0; a < 3; ++a) {
            const double x = index[a];
            if (!(x >= -kOutsideTolerance && x <= top[a] + kOutsideTolerance)) outside = std::min(outside, v);
            u[a] = x > 0.0 ? (x < top[a] ? x : top[a]) : 0.0;  // clamp; NaN -> 0
            home[a] = static_cast<std::int64_t>(std::floor(u[a]));
          }
          out[v] = static_cast<float>(trilinear_detail::trilinear(s, u, home));
        }
        return outside;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
}

void check_inside(std::size_t outside, const float* positions) {
  if (outside == kNone) return;
  const float* p = positions + 3 * outside;
  char where[160];
  std::snprintf(where, sizeof where, "(%g, %g, %g)", double(p[0]), double(p[1]), double(p[2]));
  throw Error(ErrorCode::InvalidArgument, "vertex values: vertex " + std::to_string(outside) + " at " + where +
                                              " lies outside the values volume (is it on the mesh's grid?)");
}

}  // namespace

void vertex_values(const float* positions, std::size_t count, const SampleBox& box, float* out, bool world) {
  box.view.validate();
  const std::size_t outside = with_voxel_type(box.view.type, [&](auto tag) {
    const trilinear_detail::BoxSamples<voxel_of<decltype(tag)>> samples(box);
    if (world && box.view.direction != kIdentity) return sample(positions, count, samples, WorldToIndex(box.view), out);
    return sample(positions, count, samples, FrameToIndex{box.view.origin, box.view.spacing}, out);
  });
  check_inside(outside, positions);
}

}  // namespace eg
