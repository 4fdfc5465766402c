// Marching Tetrahedra on two lattices, one kernel parameterised by the lattice
// (a runtime description: lattice points, lattice edges, tetrahedra; see
// marching_tetrahedra.cpp). Conventions are those of the cube kernel (edgegroups.h):
// "below" is value < isovalue, cut points linear (plus the Perlin gain) and clamped to
// [kCutMargin, 1 - kCutMargin] along their edge, triangle normals along -grad f, one
// vertex per active lattice edge, order independent of the thread count.
//
// Lattices
// - Kuhn (Freudenthal): the grid points; every grid cube is cut into the 6 tetrahedra
//   (0,0,0) -> +a -> +b -> +c -> (1,1,1) along its main diagonal, the same in every
//   cube, so neighbouring cubes agree on the shared face diagonals. Lattice edges per
//   grid point: +x, +y, +z, +x+y, +x+z, +y+z, +x+y+z.
// - BCC: the grid points plus the cell centres, whose value is the trilinear
//   interpolant there (the mean of the cell's 8 corners). Tetrahedra: for every pair of
//   face-adjacent cells, the 4 tetrahedra (centre, centre', one edge of the shared face)
//   of the BCC Delaunay tessellation. Lattice edges: grid +x, +y, +z; centre to each of
//   its 8 corners; centre to centre +x, +y, +z.
//   Boundary: faces on the volume boundary have one cell and are skipped (no half
//   tetrahedra), so every triangle comes from a true BCC tetrahedron and has a BCC edge
//   group. The tetrahedra cover the box minus the pyramids (boundary cell centre,
//   boundary face). A surface is closed when all samples of the two outermost sample
//   layers are on one side (then the boundary cells' centres are too); a surface that
//   reaches closer to the volume boundary is open there, as Marching Cubes is at the
//   volume boundary itself.
//
// Vertex order: grid row by grid row (z, then y); within a row the lattice edge types in
// the order above, each by increasing x (for BCC, the centres of cell row (y, z) belong
// to grid row (y, z)). Triangles: cell by cell in x-fastest order, within a cell the
// tetrahedra in lattice order. A 2-2 split's quad is cut by the diagonal whose two
// triangles have the better worst radius ratio on the final vertex positions (the first
// diagonal of the case on ties); the quad is inside one tetrahedron, so no neighbour
// needs to agree.
//
// Face groups: the edge group (engine/tet_groups.h: tet::edge_groups of Cell::Kuhn,
// 10 groups, or Cell::Bcc, 4 groups) of the triangle's three tetrahedron edges,
// each tetrahedron numbered as the canonical one (Kuhn: along its path; BCC: the face
// edge's two ends, then the two centres).
#pragma once

#include <cstddef>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"
#include "engine/tet_groups.h"

namespace eg {

struct MarchingTetrahedraParams {
  Cell cell = Cell::Kuhn;  // Kuhn or Bcc
  double isovalue = 0.0;
  bool normals = false;      // -grad f, interpolated along the edge (central differences at
                             // grid points, the trilinear gradient at cell centres)
  bool face_groups = false;  // fill Mesh::face_groups with the lattice's edge groups
  CutPolicy cut;             // gain only (Macet is for cube cells)
  ProgressCallback progress;
  ExtractStats* stats = nullptr;  // vertices_moved / max_displacement of the gain, flat_gradients

  // A brick of a larger grid (out of core; accel/), as for the cube kernel
  // (engine/marching_cubes.h): the view holds the samples from `offset` (the global
  // index of its sample (0,0,0)) on, the whole grid has `grid` samples, and only the
  // tetrahedra of the cells whose corners lie in the global sample box [box_lo, box_hi]
  // (inclusive) are extracted, with the vertices of their edges. Positions and the
  // boundary rules use global indices, so a brick gives its vertices bit for bit as the
  // whole grid would. The view must hold the box grown by placement_halo
  // (engine/cut_policy.h) where the grid does. Default (grid all zero): the whole view.
  Dims offset{0, 0, 0};
  Dims grid{0, 0, 0};
  Dims box_lo{0, 0, 0}, box_hi{0, 0, 0};
  // When given, receives the global lattice edge key (engine/grid_keys.h) of every vertex.
  Buffer<std::uint64_t>* vertex_edges = nullptr;
};

// The parameters come from plan_extraction (engine/extract_options.h), which validated
// them. Runs in the caller's oneTBB arena. Throws Error(InvalidArgument) when a brick's
// view does not hold its box and halo, Error(Unsupported) for more than 2^32 - 1
// vertices and Error(Cancelled) when progress returns false.
Mesh marching_tetrahedra(const VolumeView& volume, const MarchingTetrahedraParams& params);

}  // namespace eg
