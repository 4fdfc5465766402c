// The global order of the bricks of an out-of-core extraction: the active bricks sorted
// by the Morton code of their coordinates (engine/brick_grid.h). The welded mesh's
// vertices and triangles come in this order, brick after brick, so a contiguous run of
// it (what one rank of a distributed extraction takes) is a compact block of the volume
// and a contiguous part of the output file.
#pragma once

#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"

namespace eg {

// The bricks active at `isovalue` (accel/span_index.h) in the global order; none when
// the grid has no cells. `ranges` must be for `grid`.
std::vector<std::uint32_t> ordered_active_bricks(const BrickGrid& grid, const BrickRanges& ranges, double isovalue);

}  // namespace eg
