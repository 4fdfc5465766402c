// The lattices of Marching Tetrahedra as data (engine/marching_tetrahedra.h): the
// points, edge types and tetrahedra of Kuhn's and the BCC lattice, and everything the
// kernel derives from them once — which lattice edge each tetrahedron edge is, which
// tetrahedra use a lattice edge, and the triangles of the 16 sign cases with their
// winding and edge groups.
//
// A lattice is described relative to a base grid index (x, y, z):
// - points: (kind, offset) with kind 0 a grid point (x, y, z) + offset and kind 1 the
//   centre of cell (x, y, z) + offset, at grid coordinates + 1/2;
// - edge types: from the point (kind, base) to a point (kind', base + d), d >= 0;
// - tetrahedra of the cell (x, y, z): four points each, numbered as the canonical
//   tetrahedron of engine/tet_groups.h. A tetrahedron exists when its four points do.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg::tet {

using Offset = std::array<int, 3>;

struct PointRef {
  int kind = 0;  // 0 grid point, 1 cell centre
  Offset d{0, 0, 0};
  bool operator==(const PointRef& o) const { return kind == o.kind && d == o.d; }
};

struct EdgeType {
  int from_kind = 0;  // the edge starts at (from_kind, base); its cut parameter runs from there
  PointRef to;
};

struct TetEdgeRef {
  int type = 0;     // lattice edge type
  Offset anchor{};  // the lattice edge's base, relative to the cell
  int rank_key = 0; // index into TetLattice::rank_keys of (type, anchor y, anchor z)
};

struct TetTriangle {
  std::array<std::int8_t, 3> edges{};  // local tetrahedron edges, wound along -grad f
  std::uint8_t group = 0;              // edge group in tet::edge_groups(cell)
};

struct TetCase {
  int count = 0;  // 0, 1 (a star) or 2 (a quad)
  // tri[d][k]: triangle k of diagonal d. A star uses tri[0][0]; a quad has the two
  // triangulations d = 0, 1 of its four cut points.
  TetTriangle tri[2][2];
};

struct LatticeTet {
  std::array<PointRef, 4> v;
  std::array<TetEdgeRef, 6> edge;
  Offset lim{};  // the tetrahedron of cell c exists iff c[a] + lim[a] < N[a] for every axis
  std::array<TetCase, 16> cases;  // by sign mask: bit i set when vertex i is below
};

struct Occurrence {
  int tet = 0;
  Offset cell{};  // the lattice edge with base b is an edge of tetrahedron `tet` of cell b + cell
};

struct RankKey {
  int type = 0, dy = 0, dz = 0;  // edges of `type` anchored in the grid row (y + dy, z + dz)
};

struct TetLattice {
  Cell cell = Cell::Kuhn;
  bool centres = false;
  std::vector<EdgeType> edges;
  std::vector<std::vector<Occurrence>> occurrences;  // per edge type
  std::vector<LatticeTet> tets;
  std::vector<PointRef> cell_points;  // the distinct points of a cell's tetrahedra
  std::vector<RankKey> rank_keys;
  std::array<std::array<std::array<bool, 2>, 2>, 2> rows{};  // [kind][dy][dz]: state rows a cell row needs
  // The samples a row's work at x reads lie in x .. x + reach (and likewise in y and z):
  // 1 for Kuhn, 2 for BCC (the centre of the next cell).
  int reach = 1;
};

// The lattice of a tetrahedral cell (Cell::Kuhn or Cell::Bcc), built on first use.
const TetLattice& lattice(Cell cell);

}  // namespace eg::tet
