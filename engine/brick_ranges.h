// Per-brick value ranges for sources that do not store them (a plain .vdb, a raw file,
// caller memory): one pass over the source, a row of bricks at a time, so memory stays
// at one brick row per thread.
#pragma once

#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"

namespace eg {

// Throws what source.read_box throws, and Error(Cancelled) when progress asks to stop.
// Runs in the caller's oneTBB arena.
BrickRanges compute_brick_ranges(const VolumeSource& source, std::int64_t brick, const ProgressCallback& progress = {});
// The ranges of the bricks of `grid` (a region of interest's bricks, numbered as the grid
// numbers them), reading only their samples.
BrickRanges compute_brick_ranges(const VolumeSource& source, const BrickGrid& grid, const ProgressCallback& progress = {});

// The same for the brick rows [row_begin, row_end) only (row j + counts[1] * k holds the
// bricks (0..counts[0] - 1, j, k), contiguous in brick index), which are all it reads:
// the ranks of a distributed extraction share the pass. The other bricks' entries are
// NaN, NaN.
BrickRanges compute_brick_ranges(const VolumeSource& source, std::int64_t brick, std::int64_t row_begin,
                                 std::int64_t row_end, const ProgressCallback& progress = {});
// The same over the bricks of any grid (a region of interest's bricks, numbered as the
// grid numbers them, rows of its counts): only their samples are read.
BrickRanges compute_brick_ranges(const VolumeSource& source, const BrickGrid& grid, std::int64_t row_begin,
                                 std::int64_t row_end, const ProgressCallback& progress = {});

// The ranges of the bricks' boxes grown by `halo` samples (0 <= halo <= brick) past
// their high sides, what decides their activity when the cells read that far
// (surface_halo, engine/cut_policy.h): each brick's range joined with those of the
// bricks after it along any of the axes. Bricks without a finite sample (NaN, NaN)
// add nothing.
BrickRanges grown_ranges(const BrickRanges& ranges, std::int64_t halo);

}  // namespace eg
