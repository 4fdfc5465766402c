// The cells the repair pass (engine/repair.h) works on: grid edges and cells by their
// global keys, the two ways of finding a cell of a mesh (the kernel's row bookkeeping
// and per-vertex/per-triangle keys), and what the pass keeps of a visited cell (its
// case, the vertex of each of its edges, its triangle slots, its trilinear interpolant).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/cell_locator.h"
#include "engine/grid_keys.h"
#include "engine/quality.h"
#include "engine/repair.h"
#include "engine/sample_field.h"

namespace eg::repair {

// The (up to four) cells sharing a grid edge, in ascending id, with the edge's number
// (engine/cube.h) in each. Returns how many there are.
int cells_around(const GridEdge& edge, const Dims& grid, std::uint64_t cells[4], int edge_in_cell[4]);

// A cell the pass visits.
struct RepairCell {
  std::uint64_t id = 0;
  std::int64_t corner[3] = {0, 0, 0};  // global index of corner 0
  int case_index = 0;
  std::array<std::uint32_t, 12> vertex{};  // per cube edge: its vertex, or kNoVertex
  std::array<std::uint64_t, CaseTable::kMaxTriangles> slots{};  // its triangles, in the kernel's order
  int slot_count = 0;
  // The trilinear interpolant in the cell's unit coordinates (u, v, w):
  // c0 + c1 u + c2 v + c3 w + c4 uv + c5 uw + c6 vw + c7 uvw (for cheap gradients).
  std::array<double, 8> trilinear{};
};

// Loads the cell `id` of the mesh: false when the mesh has no such cell. Reads the
// cell's samples when it has triangles. Throws Error(InvalidArgument) when the mesh does
// not fit the field there (a polygon corner without a vertex, more triangles than a case
// has).
bool load_cell(std::uint64_t id, const RepairMesh& mesh, const CaseTable& table, const SampleField& field,
               RepairCell& out);

// True when the triangle (a, b, c) of the cell faces along +grad f: its right-hand
// normal against the gradient of the cell's trilinear interpolant at its centroid
// (world units). The kernel's triangles face along -grad f (edgegroups.h).
bool folded(const RepairCell& cell, const Vec3& spacing, const Vec3& origin, const Point3d& a, const Point3d& b,
            const Point3d& c);

}  // namespace eg::repair
