#include "engine/brick_ranges.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/progress.h"
#include "engine/voxel_dispatch.h"

namespace eg {
namespace {

// Finite min and max of n samples of type T; NaN, NaN when there is none.
struct Span {
  double lo, hi;
};

template <class T>
Span span_of(const T* v, std::size_t n) {
  if constexpr (std::is_integral_v<T>) {
    T lo = v[0], hi = v[0];
    for (std::size_t i = 1; i < n; ++i) lo = std::min(lo, v[i]), hi = std::max(hi, v[i]);
    return {double(lo), double(hi)};
  } else {
    T lo = std::numeric_limits<T>::infinity(), hi = -lo;
    bool any = false;
    for (std::size_t i = 0; i < n; ++i)
      if (v[i] == v[i]) lo = std::min(lo, v[i]), hi = std::max(hi, v[i]), any = true;
    if (!any) return {std::nan(""), std::nan("")};
    return {double(lo), double(hi)};
  }
}

}  // namespace

BrickRanges compute_brick_ranges(const VolumeSource& source, std::int64_t brick, const ProgressCallback& progress) {
  const BrickGrid grid(source.info().dims, brick);
  return compute_brick_ranges(source, grid, 0, grid.counts()[1] * grid.counts()[2], progress);
}

BrickRanges compute_brick_ranges(const VolumeSource& source, std::int64_t brick, std::int64_t row_begin,
                                 std::int64_t row_end, const ProgressCallback& progress) {
  return compute_brick_ranges(source, BrickGrid(source.info().dims, brick), row_begin, row_end, progress);
}

BrickRanges compute_brick_ranges(const VolumeSource& source, const BrickGrid& grid, const ProgressCallback& progress) {
  return compute_brick_ranges(source, grid, 0, grid.counts()[1] * grid.counts()[2], progress);
}

BrickRanges compute_brick_ranges(const VolumeSource& source, const BrickGrid& grid, std::int64_t row_begin,
                                 std::int64_t row_end, const ProgressCallback& progress) {
  const VolumeInfo& info = source.info();
  BrickRanges out;
  out.brick = grid.brick();
  out.counts = grid.counts();
  out.min.assign(std::size_t(grid.size()), std::nan(""));
  out.max.assign(std::size_t(grid.size()), std::nan(""));
  row_begin = std::max<std::int64_t>(0, row_begin);
  row_end = std::min(grid.counts()[1] * grid.counts()[2], row_end);
  ProgressReporter reporter(progress, double(std::max<std::int64_t>(0, row_end - row_begin)));
  tbb::parallel_for(row_begin, std::max(row_begin, row_end), [&](std::int64_t row) {
    if (reporter.cancelled()) return;
    const std::int64_t first = row * grid.counts()[0];
    BrickBox box = grid.box(first);
    box.hi[0] = grid.box(first + grid.counts()[0] - 1).hi[0];  // the whole row of bricks in one read
    Buffer<unsigned char> bytes;
    source.read_box(box.lo, box.hi, bytes);
    const Dims n{box.hi[0] - box.lo[0] + 1, box.hi[1] - box.lo[1] + 1, box.hi[2] - box.lo[2] + 1};
    with_voxel_type(info.type, [&](auto tag) {
      using T = voxel_of<decltype(tag)>;
      const T* v = reinterpret_cast<const T*>(bytes.data());
      for (std::int64_t i = 0; i < grid.counts()[0]; ++i) {
        const BrickBox b = grid.box(first + i);
        Span s{std::nan(""), std::nan("")};
        for (std::int64_t z = 0; z < n[2]; ++z)
          for (std::int64_t y = 0; y < n[1]; ++y) {
            const Span r = span_of(v + (b.lo[0] - box.lo[0]) + n[0] * (y + n[1] * z), std::size_t(b.hi[0] - b.lo[0] + 1));
            if (r.lo != r.lo) continue;
            if (s.lo != s.lo) s = r;
            s.lo = std::min(s.lo, r.lo), s.hi = std::max(s.hi, r.hi);
          }
        out.min[std::size_t(first + i)] = s.lo;
        out.max[std::size_t(first + i)] = s.hi;
      }
    });
    reporter.advance(1.0);
  });
  reporter.check();
  reporter.finish();
  return out;
}

BrickRanges grown_ranges(const BrickRanges& ranges, std::int64_t halo) {
  if (halo == 0) return ranges;
  if (halo < 0 || halo > ranges.brick) throw Error(ErrorCode::Internal, "a brick halo past the next brick");
  BrickRanges out = ranges;
  const Dims& c = ranges.counts;
  for (std::int64_t k = 0; k < c[2]; ++k)
    for (std::int64_t j = 0; j < c[1]; ++j)
      for (std::int64_t i = 0; i < c[0]; ++i) {
        double lo = std::nan(""), hi = std::nan("");
        for (std::int64_t dk = 0; dk < 2 && k + dk < c[2]; ++dk)
          for (std::int64_t dj = 0; dj < 2 && j + dj < c[1]; ++dj)
            for (std::int64_t di = 0; di < 2 && i + di < c[0]; ++di) {
              const std::size_t n = std::size_t((i + di) + c[0] * ((j + dj) + c[1] * (k + dk)));
              if (!(ranges.min[n] == ranges.min[n])) continue;  // no finite sample
              lo = lo == lo ? std::min(lo, ranges.min[n]) : ranges.min[n];
              hi = hi == hi ? std::max(hi, ranges.max[n]) : ranges.max[n];
            }
        const std::size_t n = std::size_t(i + c[0] * (j + c[1] * k));
        out.min[n] = lo;
        out.max[n] = hi;
      }
  return out;
}

}  // namespace eg
