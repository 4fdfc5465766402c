// How a grid of samples is cut into bricks (see eg::BrickRanges): brick (i, j, k) of
// size B owns the cells [i*B, min((i+1)*B, X-1)) in x (likewise y, z) and holds the
// samples of their corners, so neighbouring bricks share one layer of samples. Every
// cell lies in exactly one brick; every grid edge in the bricks whose boxes contain it.
#pragma once

#include <algorithm>
#include <cstdint>

#include "edgegroups/edgegroups.h"

namespace eg {

struct BrickBox {
  Dims lo{0, 0, 0}, hi{0, 0, 0};  // inclusive sample range
};

class BrickGrid {
 public:
  BrickGrid(const Dims& dims, std::int64_t brick) : dims_(dims), brick_(brick) {
    if (brick < 1) throw Error(ErrorCode::InvalidArgument, "the brick size must be at least one cell");
    for (int a = 0; a < 3; ++a) counts_[a] = std::max<std::int64_t>(1, (dims[a] - 1 + brick - 1) / brick);
  }
  const Dims& dims() const { return dims_; }
  std::int64_t brick() const { return brick_; }
  const Dims& counts() const { return counts_; }
  std::int64_t size() const { return counts_[0] * counts_[1] * counts_[2]; }

  Dims coords(std::int64_t index) const {
    return {index % counts_[0], (index / counts_[0]) % counts_[1], index / (counts_[0] * counts_[1])};
  }
  std::int64_t index(const Dims& c) const { return c[0] + counts_[0] * (c[1] + counts_[1] * c[2]); }

  // The samples of brick `index` (its cells and their corners).
  BrickBox box(std::int64_t index) const {
    const Dims c = coords(index);
    BrickBox b;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(c[a] * brick_, std::max<std::int64_t>(0, dims_[a] - 1));
      b.hi[a] = std::min((c[a] + 1) * brick_, dims_[a] - 1);
    }
    return b;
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
  Dims dims_;
  std::int64_t brick_;
  Dims counts_{1, 1, 1};
};

}  // namespace eg
