// ExtractOptions (the public API) to kernel parameters: the one place that validates
// the options, shared by eg::extract (engine/extract.cpp) and the brick pipeline
// (accel/pipeline.cpp).
#pragma once

#include "edgegroups/edgegroups.h"
#include "engine/marching_cubes.h"
#include "engine/repair.h"

namespace eg {

// Throws Error(InvalidArgument) naming the first bad option.
MarchingCubesParams kernel_params(const ExtractOptions& options);

// The repair pass's parameters (engine/repair.h); throws Error(InvalidArgument) on a bad
// threshold or pass count and Error(Unsupported) for repair on tetrahedral cells.
RepairParams repair_params(const ExtractOptions& options);

}  // namespace eg
