// The isovalue error (paper Table 3): trilinear interpolant minus isovalue, sampled on a
// barycentric lattice over every triangle. See engine/isovalue_error.h.
#include "engine/isovalue_error.h"

#include "engine/mesh_check.h"
#include "engine/orientation.h"
#include "engine/sample_field.h"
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

// The samples of a box of a larger grid, by global index (the Sampler of Trilinear).
template <class T>
class BoxSamples {
 public:
  explicit BoxSamples(const SampleBox& b)
      : data_(static_cast<const T*>(b.view.data)), local_(b.view.dims), offset_(b.offset), grid_(b.grid),
        spacing_(b.view.spacing), origin_(b.view.origin) {}
  double at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    // Within the box by construction (the home cell, the halo); a position rounded so far
    // off its cell that it would need a sample past the box reads the box's nearest one.
    x = std::clamp<std::int64_t>(x - offset_[0], 0, local_[0] - 1);
    y = std::clamp<std::int64_t>(y - offset_[1], 0, local_[1] - 1);
    z = std::clamp<std::int64_t>(z - offset_[2], 0, local_[2] - 1);
    return static_cast<double>(data_[(z * local_[1] + y) * local_[0] + x]);
  }
  const Dims& grid() const { return grid_; }
  const Vec3& spacing() const { return spacing_; }
  const Vec3& origin() const { return origin_; }

 private:
  const T* data_;
  Dims local_, offset_, grid_;
  Vec3 spacing_, origin_;
};

// The samples of a SampleField (a volume source read tile by tile, out of core).
class FieldSamples {
 public:
  explicit FieldSamples(const SampleField& f) : f_(f), grid_(f.dims()), spacing_(f.spacing()), origin_(f.origin()) {}
  double at(std::int64_t x, std::int64_t y, std::int64_t z) const { return f_.value(x, y, z); }
  const Dims& grid() const { return grid_; }
  const Vec3& spacing() const { return spacing_; }
  const Vec3& origin() const { return origin_; }

 private:
  const SampleField& f_;
  Dims grid_;
  Vec3 spacing_, origin_;
};

// A sample this close to a face of its triangle's home cell (in cells) is interpolated in
// the home cell. Rounding of float positions can put a sample on a cell face a hair
// outside it; the home cell's samples are what a brick holds, so in core and out of
// core then read the same corners and give the same numbers.
constexpr double kHomeTolerance = 1.0 / 256.0;

// Trilinear interpolation at a global index-space point that the caller has already
// clamped to [0, grid - 1], in the cell that holds it (or the home cell, see above).
template <class Samples>
double trilinear(const Samples& s, const double u[3], const std::int64_t home[3]) {
  const Dims& grid = s.grid();
  std::int64_t i0[3], i1[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    // The cell whose low corner is floor(u), except on the last sample, which belongs to
    // the last cell (with weight 1 on its high corner).
    std::int64_t lo = static_cast<std::int64_t>(std::floor(u[a]));
    if (u[a] >= double(home[a]) - kHomeTolerance && u[a] <= double(home[a] + 1) + kHomeTolerance) lo = home[a];
    lo = std::max<std::int64_t>(0, std::min(lo, grid[a] - 2));
    i0[a] = lo;
    i1[a] = std::min(lo + 1, grid[a] - 1);  // a single sample: weight on i0 only
    f[a] = i1[a] > i0[a] ? u[a] - double(lo) : 0.0;
  }
  // Skip the high corners that carry no weight, so a NaN there does not poison a sample
  // lying exactly on a cell face (and a brick needs no sample past its far faces).
  auto lerp = [](double a, double b, double t) { return t == 0.0 ? a : a + t * (b - a); };
  auto row = [&](std::int64_t y, std::int64_t z) {
    return lerp(s.at(i0[0], y, z), f[0] == 0.0 ? 0.0 : s.at(i1[0], y, z), f[0]);
  };
  auto plane = [&](std::int64_t z) { return lerp(row(i0[1], z), f[1] == 0.0 ? 0.0 : row(i1[1], z), f[1]); };
  return lerp(plane(i0[2]), f[2] == 0.0 ? 0.0 : plane(i1[2]), f[2]);
}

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

// Index-space coordinates of a position in the kernels' axis-aligned frame,
// (p - origin) / spacing. A mesh in world space of an oriented volume maps back with
// WorldToIndex (engine/orientation.h) instead.
class FrameToIndex {
 public:
  template <class Samples>
  explicit FrameToIndex(const Samples& field) : origin_(field.origin()), spacing_(field.spacing()) {}
  Vec3 operator()(const float* p) const {
    Vec3 u;
    for (int a = 0; a < 3; ++a) u[a] = (double(p[a]) - origin_[a]) / spacing_[a];
    return u;
  }

 private:
  Vec3 origin_, spacing_;
};

template <class Samples, class ToIndex>
Accumulator accumulate(const float* positions, const std::uint32_t* triangles, std::size_t count,
                       const Samples& field, const ToIndex& to_index, double iso, int k) {
  double box[3];
  for (int a = 0; a < 3; ++a) box[a] = double(field.grid()[a] - 1);
  const double inv_k = 1.0 / k;

  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, count, 4096), Accumulator{},
      [&](const tbb::blocked_range<std::size_t>& r, Accumulator acc) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          // The corners in index space; the map is affine, so the lattice can be laid out
          // there directly.
          double c[3][3];
          for (int v = 0; v < 3; ++v) {
            const std::size_t id = triangles[3 * t + v];
            const Vec3 index = to_index(positions + 3 * id);
            for (int a = 0; a < 3; ++a) {
              const double u = index[a];
              // Written so that NaN counts as outside.
              if (!(u >= -kOutsideTolerance && u <= box[a] + kOutsideTolerance)) acc.outside = std::min(acc.outside, id);
              c[v][a] = u;
            }
          }
          // The home cell: the one holding the centroid (a Marching Cubes triangle's own cell).
          std::int64_t home[3];
          for (int a = 0; a < 3; ++a) {
            const double centre = (c[0][a] + c[1][a] + c[2][a]) / 3.0;
            const double clamped = centre > 0.0 ? (centre < box[a] ? centre : box[a]) : 0.0;  // NaN -> 0
            home[a] = static_cast<std::int64_t>(std::floor(clamped));
          }
          for (int i = 0; i <= k; ++i) {
            for (int j = 0; i + j <= k; ++j) {
              const double wa = i * inv_k, wb = j * inv_k, wc = double(k - i - j) * inv_k;
              double u[3];
              for (int a = 0; a < 3; ++a) {
                const double x = wa * c[0][a] + wb * c[1][a] + wc * c[2][a];
                u[a] = x > 0.0 ? (x < box[a] ? x : box[a]) : 0.0;  // clamp; NaN -> 0
              }
              const double e = trilinear(field, u, home) - iso;
              if (!std::isfinite(e)) continue;
              acc.lo = std::min(acc.lo, e);
              acc.hi = std::max(acc.hi, e);
              ++acc.samples;
            }
          }
        }
        return acc;
      },
      [](Accumulator a, const Accumulator& b2) {
        a.join(b2);
        return a;
      });
}

void check_arguments(double iso, int k) {
  if (k < 1 || k > 64) throw Error(ErrorCode::InvalidArgument, "isovalue_error: k must be in [1, 64], got " + std::to_string(k));
  if (!std::isfinite(iso)) throw Error(ErrorCode::InvalidArgument, "isovalue_error: the isovalue must be finite");
}

IsovalueErrorReport result_of(const Accumulator& acc, const float* positions, int k) {
  if (acc.outside != std::numeric_limits<std::size_t>::max()) {
    const float* p = positions + 3 * acc.outside;
    char where[160];
    std::snprintf(where, sizeof where, "(%g, %g, %g)", double(p[0]), double(p[1]), double(p[2]));
    throw Error(ErrorCode::InvalidArgument,
                "isovalue_error: vertex " + std::to_string(acc.outside) + " at " + where +
                    " lies outside the volume (does the mesh belong to it? check its spacing and origin)");
  }
  IsovalueErrorReport result;
  result.samples_per_triangle = (k + 1) * (k + 2) / 2;
  result.samples = acc.samples;
  if (acc.samples > 0) {
    result.min = acc.lo;
    result.max = acc.hi;
  }
  return result;
}

// world: the positions are in world space (the whole mesh of extract(), moved by the
// view's direction); else in the axis-aligned frame (a brick's piece before it is moved).
IsovalueErrorReport measure(const float* positions, const std::uint32_t* triangles, std::size_t count,
                            const SampleBox& box, double iso, int k, bool world) {
  check_arguments(iso, k);
  box.view.validate();
  const Accumulator acc = with_voxel_type(box.view.type, [&](auto tag) {
    const BoxSamples<voxel_of<decltype(tag)>> samples(box);
    if (world && box.view.direction != kIdentity)
      return accumulate(positions, triangles, count, samples, WorldToIndex(box.view), iso, k);
    return accumulate(positions, triangles, count, samples, FrameToIndex(samples), iso, k);
  });
  return result_of(acc, positions, k);
}

}  // namespace

IsovalueErrorReport isovalue_error(const Mesh& mesh, const VolumeView& volume, double iso, int k) {
  volume.validate();
  check_mesh(mesh, "isovalue_error");
  return measure(mesh.positions.data(), mesh.triangles.data(), mesh.triangle_count(),
                 SampleBox{volume, {0, 0, 0}, volume.dims}, iso, k, /*world=*/true);
}

IsovalueErrorReport isovalue_error(const float* positions, const std::uint32_t* triangles, std::size_t count,
                                   const SampleBox& box, double iso, int k) {
  return measure(positions, triangles, count, box, iso, k, /*world=*/false);
}

IsovalueErrorReport isovalue_error(const float* positions, const std::uint32_t* triangles, std::size_t count,
                                   const SampleField& field, double iso, int k) {
  check_arguments(iso, k);
  const FieldSamples samples(field);
  return result_of(accumulate(positions, triangles, count, samples, FrameToIndex(samples), iso, k), positions, k);
}

void merge_isovalue_error(IsovalueErrorReport& into, const IsovalueErrorReport& part) {
  if (part.samples == 0) return;
  if (into.samples == 0) {
    into.min = part.min;
    into.max = part.max;
  } else {
    into.min = std::min(into.min, part.min);
    into.max = std::max(into.max, part.max);
  }
  into.samples += part.samples;
  into.samples_per_triangle = part.samples_per_triangle;
}

}  // namespace eg
