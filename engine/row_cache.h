// What the Marching Cubes kernel's vertex pass computes per grid point of a sample row —
// the central-difference gradients and, under Macet::Warp, the point's warp — kept per
// task for the rows that will read it again, so that each grid point's values are
// computed once rather than once for each of the three rows of edges that reach it (its
// own, the row below in y, the row below in z).
//
// The pass visits rows in tiles (tile_row): kTileRows rows of y, all z slices, slice by
// slice, so the rows a row reads (y+1 and z+1) are the ones the next rows of the tile
// read as their own. The cache holds two slices of a tile (kTileRows + 1 rows each) and
// remembers the x range filled in each row; a row asked for over a wider range gets only
// the missing part filled. Every value is a function of its grid point alone, so the
// cached values are the bits the row's own computation gives, whatever the order.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "edgegroups/edgegroups.h"

namespace eg {

// Rows of y per tile of the vertex pass.
inline constexpr std::int64_t kTileRows = 8;

// The box row (r = y + Y z) of the pass's ordinal o: tiles of kTileRows rows of y (the
// last one narrower), each walked slice by slice, y fastest.
inline std::int64_t tile_row(std::int64_t o, std::int64_t Y, std::int64_t Z) {
  const std::int64_t tile = o / (kTileRows * Z), rest = o % (kTileRows * Z);
  const std::int64_t y0 = tile * kTileRows, width = std::min(kTileRows, Y - y0);
  return y0 + rest % width + Y * (rest / width);
}

// Rows of `arrays` arrays of Real, each `stride` long, indexed by box x.
template <class Real>
class RowCache {
 public:
  RowCache(std::size_t stride, int arrays)
      : stride_(stride), arrays_(std::size_t(arrays)), data_(std::size_t(kSlots) * arrays_ * stride) {}

  // The arrays of the grid row (gy, gz) (array a at the result + a * stride), filled at
  // least over [x0, x1]: fill(x0', x1', arrays) is called for the parts not filled yet.
  template <class Fill>
  Real* row(std::int64_t gy, std::int64_t gz, std::int64_t x0, std::int64_t x1, const Fill& fill) {
    const std::size_t i = std::size_t((gz & 1) * (kTileRows + 1) + gy % (kTileRows + 1));
    Slot& s = slots_[i];
    Real* base = data_.data() + i * arrays_ * stride_;
    if (s.gy != gy || s.gz != gz) s = Slot{gy, gz, 0, -1};
    if (s.lo > s.hi) {
      fill(x0, x1, base);
      s.lo = x0, s.hi = x1;
      return base;
    }
    if (x0 < s.lo) fill(x0, s.lo - 1, base);  // also covers a gap between the ranges
    if (x1 > s.hi) fill(s.hi + 1, x1, base);  // likewise
    s.lo = std::min(s.lo, x0), s.hi = std::max(s.hi, x1);
    return base;
  }
  std::size_t stride() const { return stride_; }

 private:
  static constexpr int kSlots = int(2 * (kTileRows + 1));
  struct Slot {
    std::int64_t gy = -1, gz = -1;
    std::int64_t lo = 0, hi = -1;  // filled x range, inclusive (empty when lo > hi)
  };
  std::size_t stride_, arrays_;
  Buffer<Real> data_;
  Slot slots_[kSlots];
};

}  // namespace eg
