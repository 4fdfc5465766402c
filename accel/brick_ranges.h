// Per-brick value ranges for sources that do not store them (a plain .vdb, a raw file):
// one pass over the source, a row of bricks at a time, so memory stays at one brick row
// per thread.
#pragma once

#include <vector>

#include "accel/brick_grid.h"
#include "accel/span_index.h"
#include "edgegroups/edgegroups.h"

namespace eg {

// Throws what source.read_box throws, and Error(Cancelled) when progress asks to stop.
BrickRanges compute_brick_ranges(const VolumeSource& source, std::int64_t brick, const ProgressCallback& progress = {});

// The same ranges as the span index takes them.
std::vector<ValueSpan> value_spans(const BrickRanges& ranges);

}  // namespace eg
