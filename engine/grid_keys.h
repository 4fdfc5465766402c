// The global keys of grid edges and cells, the one encoding every stage uses to name
// them: the kernel's vertex_edges and triangle_cells, the stitcher's seams, the repair
// pass's cells. For a grid of X x Y x Z samples:
//   edge key  3 * (x + X * (y + Y * z)) + axis   for the edge from sample (x, y, z) along axis
//   cell id   x + X * (y + Y * z)                for the cell with corner 0 at (x, y, z)
//   lattice edge key  T * (x + X * (y + Y * z)) + type
//                     for the Marching Tetrahedra lattice edge of `type` (of the lattice's
//                     T types, engine/tet_lattice.h) based at (x, y, z)
#pragma once

#include <cstdint>

#include "edgegroups/edgegroups.h"

namespace eg {

// A grid edge: from sample p along axis.
struct GridEdge {
  std::int64_t p[3];
  int axis;
};

inline std::uint64_t linear_index(const Dims& grid, std::int64_t x, std::int64_t y, std::int64_t z) {
  return std::uint64_t(x + grid[0] * (y + grid[1] * z));
}

inline void decode_linear(std::uint64_t index, const Dims& grid, std::int64_t q[3]) {
  q[0] = std::int64_t(index % std::uint64_t(grid[0]));
  index /= std::uint64_t(grid[0]);
  q[1] = std::int64_t(index % std::uint64_t(grid[1]));
  q[2] = std::int64_t(index / std::uint64_t(grid[1]));
}

inline std::uint64_t edge_key(const Dims& grid, std::int64_t x, std::int64_t y, std::int64_t z, int axis) {
  return 3 * linear_index(grid, x, y, z) + std::uint64_t(axis);
}

inline GridEdge decode_edge(std::uint64_t key, const Dims& grid) {
  GridEdge e;
  e.axis = int(key % 3);
  decode_linear(key / 3, grid, e.p);
  return e;
}

// A lattice edge (engine/tet_lattice.h): of `type`, based at p.
struct LatticeEdge {
  std::int64_t p[3];
  int type;
};

inline std::uint64_t lattice_edge_key(const Dims& grid, int types, std::int64_t x, std::int64_t y, std::int64_t z,
                                      int type) {
  return std::uint64_t(types) * linear_index(grid, x, y, z) + std::uint64_t(type);
}

inline LatticeEdge decode_lattice_edge(std::uint64_t key, const Dims& grid, int types) {
  LatticeEdge e;
  e.type = int(key % std::uint64_t(types));
  decode_linear(key / std::uint64_t(types), grid, e.p);
  return e;
}

inline std::uint64_t cell_id(const Dims& grid, const std::int64_t q[3]) { return linear_index(grid, q[0], q[1], q[2]); }
inline void decode_cell(std::uint64_t id, const Dims& grid, std::int64_t q[3]) { decode_linear(id, grid, q); }

}  // namespace eg
