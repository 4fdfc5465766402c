// A SampleField (engine/sample_field.h) over a VolumeSource: samples are read on demand
// in cubic tiles and kept, so a pass that visits a few neighbourhoods of a large volume
// (the repair pass, out of core) reads only the tiles around them.
#pragma once

#include <memory>

#include "edgegroups/edgegroups.h"
#include "engine/sample_field.h"

namespace eg {

// The source must outlive the field. Thread-safe.
std::unique_ptr<SampleField> source_sample_field(const VolumeSource& source);

}  // namespace eg
