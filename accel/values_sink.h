// Per-vertex values out of core (BrickOptions::values): a sink that samples a second
// volume at the vertices of every piece passing through it, at their final positions
// (after the streaming repair pass), and hands the pieces on with MeshPiece::values.
// The values volume is read a brick at a time (the brick holding each vertex, with one
// sample around it), so memory stays at one brick of it; every vertex reads the eight
// corners of the cell that holds it, as add_vertex_values does in core.
#pragma once

#include <memory>

#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"

namespace eg {

// `info`: the extraction's grid (the values source must have its dims, else
// Error(InvalidArgument)); positions are in its axis-aligned frame. `grid`: the bricks
// to read the values in. Both sources must outlive the sink.
std::unique_ptr<MeshSink> values_sink(MeshSink& inner, const VolumeSource& values, const VolumeInfo& info,
                                      const BrickGrid& grid);

}  // namespace eg
