// A SampleField (engine/sample_field.h) over a VolumeSource: samples are read on demand
// in cubic tiles and kept, up to a byte budget, so a pass that visits a few
// neighbourhoods of a large volume (the repair pass, out of core) reads only the tiles
// around them and holds no more than the budget.
#pragma once

#include <cstddef>
#include <memory>

#include "edgegroups/edgegroups.h"
#include "engine/sample_field.h"

namespace eg {

// The source must outlive the field. Thread-safe. cache_bytes bounds the samples kept
// (in the volume's type; at least one tile of 32^3 is kept): the least recently used tiles go.
std::unique_ptr<SampleField> source_sample_field(const VolumeSource& source, std::size_t cache_bytes);

}  // namespace eg
