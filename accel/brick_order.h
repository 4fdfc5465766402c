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

// Morton: the global order above. Slabs: brick index order (x fastest, then y, then z),
// which completes the slabs of bricks of one z one after another, as the streaming
// repair pass (accel/repair_window.h) needs; the distributed extraction, which does not
// take that pass, uses Morton.
enum class BrickOrder { Morton, Slabs };

// The bricks active at `isovalue` (accel/span_index.h) in the given order; none when the
// grid has no cells. `ranges` must be for `grid`.
std::vector<std::uint32_t> ordered_active_bricks(const BrickGrid& grid, const BrickRanges& ranges, double isovalue,
                                                 BrickOrder order = BrickOrder::Morton);

}  // namespace eg
