// The cells the repair pass (engine/repair.h) works on: grid edges and cells by their
// global keys, which triangles of a mesh belong to a cell, and what the pass keeps of a
// visited cell (its case, the vertex of each of its edges, its triangle slots, its
// samples).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/grid_keys.h"
#include "engine/quality.h"
#include "engine/sample_field.h"

namespace eg::repair {

inline constexpr std::uint32_t kNoVertex = 0xffffffffu;

// The (up to four) cells sharing a grid edge, in ascending id, with the edge's number
// (engine/cube.h) in each. Returns how many there are.
int cells_around(const GridEdge& edge, const Dims& grid, std::uint64_t cells[4], int edge_in_cell[4]);

// Which triangles of a mesh belong to a cell, from the kernel's triangle_cells. The
// kernel's own output is sorted by cell and is searched in place; any other order (a
// permuted or stitched mesh) is sorted once into an index.
class TrianglesByCell {
 public:
  explicit TrianglesByCell(const Buffer<std::uint64_t>& triangle_cells);
  // The triangles of the cell, ascending, into out; returns their number. Throws
  // Error(InvalidArgument) when a cell has more than a case can have.
  int find(std::uint64_t cell, std::uint64_t out[CaseTable::kMaxTriangles]) const;

 private:
  const Buffer<std::uint64_t>& cells_;
  std::vector<std::uint64_t> order_;  // triangles by (cell, index); empty when cells_ is sorted
};

// A cell the pass visits.
struct RepairCell {
  std::uint64_t id = 0;
  std::int64_t corner[3] = {0, 0, 0};  // global index of corner 0
  int case_index = 0;
  std::array<std::uint32_t, 12> vertex{};  // per cube edge: its vertex, or kNoVertex
  std::array<std::uint64_t, CaseTable::kMaxTriangles> slots{};  // its triangles, ascending
  int slot_count = 0;
  std::array<double, 8> values{};  // corner samples (engine/cube.h numbering)
  // The trilinear interpolant in the cell's unit coordinates (u, v, w):
  // c0 + c1 u + c2 v + c3 w + c4 uv + c5 uw + c6 vw + c7 uvw (for cheap gradients).
  std::array<double, 8> trilinear{};
};

// Reads the cell's samples and matches its triangles' vertices to its edges. Throws
// Error(InvalidArgument) when the mesh does not fit the field there (a polygon corner
// without a vertex, or not the case's number of triangles).
RepairCell load_cell(std::uint64_t id, const Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                     const TrianglesByCell& by_cell, const CaseTable& table, double isovalue,
                     const SampleField& field);

// True when the triangle (a, b, c) of the cell faces along +grad f: its right-hand
// normal against the gradient of the cell's trilinear interpolant at its centroid
// (world units). The kernel's triangles face along -grad f (edgegroups.h).
bool folded(const RepairCell& cell, const Vec3& spacing, const Vec3& origin, const Point3d& a, const Point3d& b,
            const Point3d& c);

}  // namespace eg::repair
