// The brick a kernel call extracts (MarchingCubesParams, MarchingTetrahedraParams: the
// fields offset, grid, box_lo, box_hi): the whole grid when none is given, and the check
// that the view holds the box with the `halo` samples its cells need around it.
#pragma once

#include <algorithm>
#include <cstdint>

#include "edgegroups/edgegroups.h"

namespace eg {

// `p` with the whole-grid defaults filled in (grid all zero: the view is the grid).
// Throws Error(InvalidArgument) when the box leaves the grid or the view's samples do not
// cover the box and its halo (clipped to the grid).
template <class Params>
Params resolve_kernel_box(const VolumeView& volume, Params p, std::int64_t halo) {
  if (p.grid == Dims{0, 0, 0}) {
    p.grid = volume.dims;
    p.offset = {0, 0, 0};
    p.box_lo = {0, 0, 0};
    p.box_hi = {volume.dims[0] - 1, volume.dims[1] - 1, volume.dims[2] - 1};
    return p;
  }
  for (int a = 0; a < 3; ++a) {
    const std::int64_t need_lo = std::max<std::int64_t>(0, p.box_lo[a] - halo);
    const std::int64_t need_hi = std::min(p.grid[a] - 1, p.box_hi[a] + halo);
    if (p.box_lo[a] < 0 || p.box_hi[a] >= p.grid[a] || p.box_lo[a] > p.box_hi[a])
      throw Error(ErrorCode::InvalidArgument, "the brick's box lies outside its grid");
    if (need_lo < p.offset[a] || need_hi >= p.offset[a] + volume.dims[a])
      throw Error(ErrorCode::InvalidArgument, "the brick's samples do not cover its box and halo");
  }
  return p;
}

}  // namespace eg
