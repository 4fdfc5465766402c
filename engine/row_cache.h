// What the Marching Cubes kernel's vertex pass computes per grid point of a sample row —
// the central-difference gradients and, under Macet::Warp, the point's warp — kept per
// task for the rows that will read it again, so that each grid point's values are
// computed once rather than once for each of the three rows of edges that reach it (its
// own, the row below in y, the row below in z).
//
// The pass visits rows in tiles (tile_row): kTileRows rows of y, all z slices, slice by
// slice, so the rows a row reads (y+1 and z+1) are the ones the next rows of the tile
// read as their own. The cache holds two slices of a tile (kTileRows + 1 rows each); a
// row's edges claim the points they read, and the kernel fills the claimed ones in one
// loop: only the ends of active edges are ever computed, each once per task. Every value is a function of its grid point alone, so the
// cached values are the bits the row's own computation gives, whatever the order.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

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

// Rows of `stride` points of `arrays` values of Real each, indexed by box x, a point's
// values side by side (value a of point x at values[x * arrays + a]: an edge reads all of
// its end's values, one cache line instead of one per array); each point is filled once,
// when first claimed (most points of a row are no edge's end).
template <class Real>
class RowCache {
 public:
  RowCache(std::size_t stride, int arrays)
      : stride_(stride), arrays_(std::size_t(arrays)), data_(std::size_t(kSlots) * arrays_ * stride),
        filled_(std::size_t(kSlots) * stride, 0) {}

  // One cached row: point x's values at values + x * arrays; they are the row's when
  // filled[x] == generation.
  struct Row {
    Real* values;
    std::uint32_t* filled;
    std::uint32_t generation;
    // Whether point x still has to be filled; marks it filled (the caller fills it).
    // Without a branch: whether a point is claimed already is data-dependent, and the
    // mispredictions cost more than the store (`perf` of the warp on Bonsai).
    bool claim(std::int64_t x) {
      const bool fresh = filled[x] != generation;
      filled[x] = generation;
      return fresh;
    }
  };

  // The grid row (gy, gz): the one cached, or a fresh one in its slot.
  Row row(std::int64_t gy, std::int64_t gz) {
    const std::size_t i = std::size_t((gz & 1) * (kTileRows + 1) + gy % (kTileRows + 1));
    Slot& s = slots_[i];
    if (s.gy != gy || s.gz != gz) s = Slot{gy, gz, ++generation_};  // stamps of older rows no longer count
    return Row{data_.data() + i * arrays_ * stride_, filled_.data() + i * stride_, s.generation};
  }
  std::size_t stride() const { return stride_; }
  std::size_t arrays() const { return arrays_; }

 private:
  static constexpr int kSlots = int(2 * (kTileRows + 1));
  struct Slot {
    std::int64_t gy = -1, gz = -1;
    std::uint32_t generation = 0;
  };
  std::size_t stride_, arrays_;
  Buffer<Real> data_;
  std::vector<std::uint32_t> filled_;
  std::uint32_t generation_ = 0;
  Slot slots_[kSlots];
};

}  // namespace eg
