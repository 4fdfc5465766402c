// Marching Cubes over a whole volume, in the edge-based passes of VTK's Flying Edges:
//   1. classify  — per x-row of samples: below/above/NaN state, active x-edges, and the
//                  trim range outside which the row is constant;
//   2. count     — per row: active y- and z-edges, and triangles per row of cells;
//   3. prefix-sum — vertex and triangle offsets per row (deterministic order);
//   4. vertices  — one vertex per active edge, placed by the cut policy;
//   5. triangles — per cell, from the case table, into the pre-allocated arrays.
// Vertex order: row by row (z, then y), and within a row its active x-edges, then
// y-edges, then z-edges, each by increasing x. Triangles: cell by cell in x-fastest
// order. Both are independent of the thread count.
#pragma once

#include "edgegroups/edgegroups.h"
#include <memory>

#include "engine/box_rows.h"
#include "engine/case_table.h"
#include "engine/cut_policy.h"
#include "engine/grid_keys.h"

namespace eg {

struct MarchingCubesParams {
  const CaseTable* table = nullptr;  // null: the classic table
  double isovalue = 0.0;
  bool normals = false;
  bool face_groups = false;  // fill Mesh::face_groups
  CutPolicy cut;    // where each active edge's vertex goes
  ProgressCallback progress;
  ExtractStats* stats = nullptr;  // optional: what the cut policy's guards did

  // A brick of a larger grid (out-of-core; accel/). The view then holds the samples
  // from `offset` (global index of its sample (0,0,0)) on, the whole grid has `grid`
  // samples, and only the cells whose corners lie in the global sample box
  // [box_lo, box_hi] (inclusive) are extracted, with the vertices of all their edges.
  // Positions, gradients and the boundary rules use global indices, so a brick gives
  // its edges' vertices bit for bit as the whole grid would. Normals and Macet read
  // one sample beyond the box: the view must hold it where the grid does.
  // Default (grid all zero): the view is the whole grid.
  Dims offset{0, 0, 0};
  Dims grid{0, 0, 0};
  Dims box_lo{0, 0, 0}, box_hi{0, 0, 0};

  // Optional outputs, one entry per vertex / triangle of the returned mesh: the global
  // key of the vertex's grid edge and the global id of each triangle's cell
  // (engine/grid_keys.h).
  Buffer<std::uint64_t>* vertex_edges = nullptr;
  Buffer<std::uint64_t>* triangle_cells = nullptr;

  // For the repair pass (engine/repair.h): the cells holding a triangle with radius ratio
  // below bad_threshold (global ids, ascending), rated as the triangles are made, and the
  // kernel's row bookkeeping, to find any cell's vertices and triangles again
  // (engine/cell_locator.h). With rows_out set, vertices that no triangle uses (on edges
  // whose every cell touches a NaN) are kept, so that the bookkeeping's vertex ids stay
  // valid: compact_unreferenced removes them after the pass.
  Buffer<std::uint64_t>* bad_cells = nullptr;
  double bad_threshold = 0.0;
  std::shared_ptr<const BoxRows>* rows_out = nullptr;
};

// Removes the vertices no triangle uses, keeping the order of the others (and of
// `vertex_edges` with them, when given). Returns whether any was removed.
bool compact_unreferenced(Mesh& mesh, Buffer<std::uint64_t>* vertex_edges = nullptr);

// The parameters come from plan_extraction (engine/extract_options.h), which validated
// them; the brick fields are checked here. Runs in the caller's oneTBB arena. Throws
// eg::Error(Unsupported) when the mesh would need more than 2^32 - 1 vertices and
// eg::Error(Cancelled) when progress returns false.
Mesh marching_cubes(const VolumeView& volume, const MarchingCubesParams& params);

}  // namespace eg
