// How a grid of samples is cut into bricks (see eg::BrickRanges): brick (i, j, k) of
// size B owns the cells [i*B, min((i+1)*B, X-1)) in x (likewise y, z) and holds the
// samples of their corners, so neighbouring bricks share one layer of samples. Every
// cell lies in exactly one brick; every grid edge in the bricks whose boxes contain it.
#pragma once

#include <algorithm>
#include <cstdint>

#include "edgegroups/edgegroups.h"
#include "engine/grid_keys.h"

namespace eg {

struct BrickBox {
  Dims lo{0, 0, 0}, hi{0, 0, 0};  // inclusive sample range
};

class BrickGrid {
 public:
  BrickGrid(const Dims& dims, std::int64_t brick) : BrickGrid(dims, brick, {0, 0, 0}, last_samples(dims)) {}
  // Only the bricks meeting the sample box [lo, hi] (inclusive; a region of interest),
  // their boxes clipped to it. They keep their places in the whole grid's lattice (so a
  // whole-grid brick's stored range covers its clipped part) and are numbered among
  // themselves, x fastest; global() gives a brick's index in the whole grid.
  BrickGrid(const Dims& dims, std::int64_t brick, const Dims& lo, const Dims& hi)
      : dims_(dims), brick_(brick), brick_mask_((brick & (brick - 1)) == 0 ? brick - 1 : -1), lo_(lo), hi_(hi) {
    if (brick < 1) throw Error(ErrorCode::InvalidArgument, "the brick size must be at least one cell");
    for (int a = 0; a < 3; ++a) {
      global_counts_[a] = std::max<std::int64_t>(1, (dims[a] - 1 + brick - 1) / brick);
      first_[a] = std::min(lo[a] / brick, global_counts_[a] - 1);
      // The last brick holding a cell of the box (the box's last cell starts at hi - 1).
      const std::int64_t last = hi[a] > lo[a] ? std::min((hi[a] - 1) / brick, global_counts_[a] - 1) : first_[a];
      counts_[a] = last - first_[a] + 1;
    }
  }
  const Dims& dims() const { return dims_; }
  std::int64_t brick() const { return brick_; }
  const Dims& counts() const { return counts_; }
  const Dims& global_counts() const { return global_counts_; }
  std::int64_t size() const { return counts_[0] * counts_[1] * counts_[2]; }
  // The sample box the bricks cover (the whole grid by default).
  const Dims& lo() const { return lo_; }
  const Dims& hi() const { return hi_; }

  Dims coords(std::int64_t index) const {
    return {index % counts_[0], (index / counts_[0]) % counts_[1], index / (counts_[0] * counts_[1])};
  }
  std::int64_t index(const Dims& c) const { return c[0] + counts_[0] * (c[1] + counts_[1] * c[2]); }
  // The index in the whole grid of brick `index`.
  std::int64_t global(std::int64_t index) const {
    const Dims c = coords(index);
    return (c[0] + first_[0]) + global_counts_[0] * ((c[1] + first_[1]) + global_counts_[1] * (c[2] + first_[2]));
  }

  // The samples of brick `index` (its cells and their corners), within the box.
  BrickBox box(std::int64_t index) const {
    const Dims c = coords(index);
    BrickBox b;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t g = c[a] + first_[a];
      b.lo[a] = std::max(lo_[a], std::min(g * brick_, std::max<std::int64_t>(0, dims_[a] - 1)));
      b.hi[a] = std::min({(g + 1) * brick_, dims_[a] - 1, hi_[a]});
    }
    return b;
  }

  // Whether a grid edge at coordinate c on axis a, across a (not along it), lies on a
  // brick seam inside the box: the bricks on both sides then hold it. (A division per
  // call unless the brick size is a power of two: the stitcher asks for every vertex.)
  bool on_seam(std::int64_t c, int a) const {
    const bool multiple = brick_mask_ >= 0 ? (c & brick_mask_) == 0 : c % brick_ == 0;
    return multiple && c > lo_[a] && c < hi_[a];
  }

  // The bricks whose boxes contain grid edge `e` (1, 2 or 4: one per side of every brick
  // seam the edge lies on), into out; returns how many.
  int edge_bricks(const GridEdge& e, std::int64_t out[4]) const {
    std::int64_t lo[3], hi[3];  // brick coordinates that contain the edge, per axis
    for (int a = 0; a < 3; ++a) {
      const std::int64_t c = std::min(e.p[a] / brick_ - first_[a], counts_[a] - 1);
      lo[a] = hi[a] = c;
      if (a != e.axis && on_seam(e.p[a], a)) lo[a] = c - 1;  // the brick below holds it too
    }
    int n = 0;
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) out[n++] = index({i, j, k});
    return n;
  }

  // The brick owning cell `c` (its corner 0), or -1 when none of the grid's bricks does
  // (outside the grid or the box).
  std::int64_t cell_brick(const std::int64_t c[3]) const {
    Dims b;
    for (int a = 0; a < 3; ++a) {
      if (c[a] < lo_[a] || c[a] + 1 > hi_[a]) return -1;
      b[a] = std::min(c[a] / brick_ - first_[a], counts_[a] - 1);
    }
    return index(b);
  }

  // The box grown by `halo` samples on every side, clipped to the grid.
  BrickBox with_halo(const BrickBox& b, std::int64_t halo) const {
    BrickBox h;
    for (int a = 0; a < 3; ++a) {
      h.lo[a] = std::max<std::int64_t>(0, b.lo[a] - halo);
      h.hi[a] = std::min(dims_[a] - 1, b.hi[a] + halo);
    }
    return h;
  }

 private:
  static Dims last_samples(const Dims& d) { return {d[0] - 1, d[1] - 1, d[2] - 1}; }

  Dims dims_;
  std::int64_t brick_;
  std::int64_t brick_mask_;  // brick - 1 for a power of two, else -1
  Dims lo_, hi_;
  Dims counts_{1, 1, 1}, global_counts_{1, 1, 1}, first_{0, 0, 0};
};

// The Z-order (Morton) code of brick coordinates: their bits interleaved, x lowest (21
// bits per axis). Out of core, bricks go in this order (accel/brick_order.h), so that a
// contiguous run of them is a compact block of the volume.
inline std::uint64_t morton_code(const Dims& c) {
  auto spread = [](std::uint64_t v) {  // bit i to bit 3i
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  return spread(std::uint64_t(c[0])) | spread(std::uint64_t(c[1])) << 1 | spread(std::uint64_t(c[2])) << 2;
}

}  // namespace eg
