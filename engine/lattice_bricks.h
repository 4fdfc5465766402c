// Which bricks hold a Marching Tetrahedra lattice edge (engine/tet_lattice.h): the
// bricks owning the cells whose tetrahedra contain it. A tetrahedron belongs to the cell
// it is listed under (for BCC, the lower of the two cells whose centres it joins), so
// every tetrahedron is extracted by exactly one brick, and a lattice edge is made by
// every brick with a tetrahedron on it. The stitcher (accel/stitcher.h) welds on this.
#pragma once

#include <cstdint>

#include "engine/brick_grid.h"
#include "engine/grid_keys.h"
#include "engine/tet_lattice.h"

namespace eg {

// The distinct bricks of `grid` with a tetrahedron that exists (all four points inside
// the grid) and contains the lattice edge `key` (engine/grid_keys.h), into out (room
// for kMaxLatticeEdgeBricks); returns how many.
inline constexpr int kMaxLatticeEdgeBricks = 8;
inline int lattice_edge_bricks(const BrickGrid& grid, const tet::TetLattice& lattice, std::uint64_t key,
                               std::int64_t out[kMaxLatticeEdgeBricks]) {
  const Dims& dims = grid.dims();
  const LatticeEdge e = decode_lattice_edge(key, dims, int(lattice.edges.size()));
  int n = 0;
  for (const tet::Occurrence& o : lattice.occurrences[std::size_t(e.type)]) {
    const tet::LatticeTet& t = lattice.tets[std::size_t(o.tet)];
    std::int64_t c[3];
    bool exists = true;
    for (int a = 0; a < 3; ++a) {
      c[a] = e.p[a] + o.cell[a];
      exists = exists && c[a] >= 0 && c[a] + t.lim[a] < dims[a];
    }
    if (!exists) continue;
    const std::int64_t b = grid.cell_brick(c);
    if (b < 0) continue;
    bool seen = false;
    for (int i = 0; i < n; ++i) seen = seen || out[i] == b;
    if (!seen) {
      if (n == kMaxLatticeEdgeBricks) throw Error(ErrorCode::Internal, "a lattice edge in too many bricks");
      out[n++] = b;
    }
  }
  return n;
}

}  // namespace eg
