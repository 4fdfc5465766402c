// Per-vertex values: a second volume on the extraction's grid sampled at every vertex
// of a mesh (Mesh::values; `--values` on the command line), by trilinear interpolation
// in the cell that holds the vertex. Computed after extraction from the vertex
// positions, so every cut policy and the repair pass are covered, and in core and out
// of core read the same eight corners for a vertex (engine/trilinear.h).
#pragma once

#include <cstddef>

#include "edgegroups/edgegroups.h"
#include "engine/isovalue_error.h"
#include "engine/sample_field.h"

namespace eg {

// The value at each of `count` vertices (3 floats each) into `out` (count floats).
// Positions are mapped to index space by the box's spacing and origin, from the kernels'
// axis-aligned frame, or with `world` from world space (through the view's direction
// too, engine/orientation.h), and clamped to the grid; a position further than 1e-3
// voxel outside the grid throws Error(InvalidArgument) (the mesh is not on this grid). A
// vertex in a cell with a NaN corner that carries weight gets NaN. The box must hold the
// cells the vertices lie in. Parallel; runs in the caller's oneTBB arena.
void vertex_values(const float* positions, std::size_t count, const SampleBox& box, float* out, bool world = false);

}  // namespace eg
