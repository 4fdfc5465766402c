// The isovalue error (paper Table 3): trilinear interpolant minus isovalue, sampled on a
// barycentric lattice over every triangle. See engine/isovalue_error.h.
#include "engine/isovalue_error.h"

#include "engine/mesh_check.h"
#include "engine/orientation.h"
#include "engine/voxel_dispatch.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

namespace eg {

namespace {

// Positions may leave the volume's box by this much (in voxels) through float rounding.
constexpr double kOutsideTolerance = 1e-3;

// Trilinear interpolation of a volume of T, x fastest, at an index-space point that the
// caller has already clamped to [0, dims - 1].
template <class T>
class Trilinear {
 public:
  Trilinear(const VolumeView& v)
      : data_(static_cast<const T*>(v.data)), X_(v.dims[0]), Y_(v.dims[1]), Z_(v.dims[2]) {}

  double operator()(const double u[3]) const {
    std::int64_t i0[3], i1[3];
    double f[3];
    const std::int64_t n[3] = {X_, Y_, Z_};
    for (int a = 0; a < 3; ++a) {
      // The cell whose low corner is floor(u), except on the last sample, which belongs to
      // the last cell (with weight 1 on its high corner).
      std::int64_t lo = static_cast<std::int64_t>(std::floor(u[a]));
      lo = std::max<std::int64_t>(0, std::min(lo, n[a] - 2));
      i0[a] = lo;
      i1[a] = std::min(lo + 1, n[a] - 1);  // n = 1: a single sample, weight on i0 only
      f[a] = i1[a] > i0[a] ? u[a] - double(lo) : 0.0;
    }
    auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return static_cast<double>(data_[(z * Y_ + y) * X_ + x]);
    };
    // Skip the high corners that carry no weight, so a NaN there does not poison a sample
    // lying exactly on a cell face.
    auto lerp = [](double a, double b, double t) { return t == 0.0 ? a : a + t * (b - a); };
    auto row = [&](std::int64_t y, std::int64_t z) {
      return lerp(at(i0[0], y, z), f[0] == 0.0 ? 0.0 : at(i1[0], y, z), f[0]);
    };
    auto plane = [&](std::int64_t z) {
      return lerp(row(i0[1], z), f[1] == 0.0 ? 0.0 : row(i1[1], z), f[1]);
    };
    return lerp(plane(i0[2]), f[2] == 0.0 ? 0.0 : plane(i1[2]), f[2]);
  }

 private:
  const T* data_;
  std::int64_t X_, Y_, Z_;
};

struct Accumulator {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  std::size_t samples = 0;
  // The lowest vertex index found outside the volume's box (deterministic), or none.
  std::size_t outside = std::numeric_limits<std::size_t>::max();

  void join(const Accumulator& o) {
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
    samples += o.samples;
    outside = std::min(outside, o.outside);
  }
};

template <class T>
Accumulator accumulate(const Mesh& mesh, const VolumeView& volume, double iso, int k) {
  const Trilinear<T> field(volume);
  const WorldToIndex to_index(volume);
  double box[3];
  for (int a = 0; a < 3; ++a) box[a] = double(volume.dims[a] - 1);
  const double inv_k = 1.0 / k;

  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.triangle_count(), 4096), Accumulator{},
      [&](const tbb::blocked_range<std::size_t>& r, Accumulator acc) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          // The corners in index space; the map is affine, so the lattice can be laid out
          // there directly.
          double c[3][3];
          for (int v = 0; v < 3; ++v) {
            const std::size_t id = mesh.triangles[3 * t + v];
            const Vec3 index = to_index(mesh.positions.data() + 3 * id);
            for (int a = 0; a < 3; ++a) {
              const double u = index[a];
              // Written so that NaN counts as outside.
              if (!(u >= -kOutsideTolerance && u <= box[a] + kOutsideTolerance)) acc.outside = std::min(acc.outside, id);
              c[v][a] = u;
            }
          }
          for (int i = 0; i <= k; ++i) {
            for (int j = 0; i + j <= k; ++j) {
              const double wa = i * inv_k, wb = j * inv_k, wc = double(k - i - j) * inv_k;
              double u[3];
              for (int a = 0; a < 3; ++a) {
                const double x = wa * c[0][a] + wb * c[1][a] + wc * c[2][a];
                u[a] = x > 0.0 ? (x < box[a] ? x : box[a]) : 0.0;  // clamp; NaN -> 0
              }
              const double e = field(u) - iso;
              if (!std::isfinite(e)) continue;
              acc.lo = std::min(acc.lo, e);
              acc.hi = std::max(acc.hi, e);
              ++acc.samples;
            }
          }
        }
        return acc;
      },
      [](Accumulator a, const Accumulator& b) {
        a.join(b);
        return a;
      });
}


}  // namespace

IsovalueError isovalue_error(const Mesh& mesh, const VolumeView& volume, double iso, int k) {
  if (k < 1 || k > 64) throw Error(ErrorCode::InvalidArgument, "isovalue_error: k must be in [1, 64], got " + std::to_string(k));
  if (!std::isfinite(iso)) throw Error(ErrorCode::InvalidArgument, "isovalue_error: the isovalue must be finite");
  volume.validate();
  check_mesh(mesh, "isovalue_error");

  const Accumulator acc = with_voxel_type(volume.type, [&](auto tag) {
    return accumulate<voxel_of<decltype(tag)>>(mesh, volume, iso, k);
  });

  if (acc.outside != std::numeric_limits<std::size_t>::max()) {
    const float* p = mesh.positions.data() + 3 * acc.outside;
    char where[160];
    std::snprintf(where, sizeof where, "(%g, %g, %g)", double(p[0]), double(p[1]), double(p[2]));
    throw Error(ErrorCode::InvalidArgument,
                "isovalue_error: vertex " + std::to_string(acc.outside) + " at " + where +
                    " lies outside the volume (does the mesh belong to it? check its spacing and origin)");
  }

  IsovalueError result;
  result.samples_per_triangle = (k + 1) * (k + 2) / 2;
  result.samples = acc.samples;
  if (acc.samples > 0) {
    result.min = acc.lo;
    result.max = acc.hi;
  }
  return result;
}

}  // namespace eg
