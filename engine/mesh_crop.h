// Cropping a mesh to a box of cells: what a region of interest keeps of a mesh that was
// extracted (and repaired) over a larger box, so that the repair pass near the region's
// faces sees the triangles beyond them, as it does on the whole volume.
#pragma once

#include <cstdint>

#include "edgegroups/edgegroups.h"

namespace eg {

// Keeps the triangles whose cell (triangle_cells[t], a cell id of `grid`,
// engine/grid_keys.h) has its corner 0 in [cells_lo, cells_hi] (inclusive, per axis),
// and the vertices they use, in their order; normals, values and face groups follow.
// `vertex_edges` (one per vertex, or empty) and `triangle_cells` are cropped alike.
void crop_to_cells(Mesh& mesh, Buffer<std::uint64_t>& vertex_edges, Buffer<std::uint64_t>& triangle_cells,
                   const Dims& grid, const Dims& cells_lo, const Dims& cells_hi);

}  // namespace eg
