// Edge groups of tetrahedral cells (Dietrich et al. 2008, Section 6 and Table 5): the
// Delaunay tetrahedron of the body-centred cubic (BCC) lattice and the Kuhn (Freudenthal)
// tetrahedron of the cubic lattice. A Marching Tetrahedra triangle has one vertex on each
// of three tetrahedron edges: a "star" (the three edges at a vertex cut off alone) or three
// of the four edges of the quad of a 2-2 split. An edge group is an orbit of those triples
// under the tetrahedron's isometries. Everything here is computed from the vertex
// coordinates: the isometries, the triples (from the 16 sign cases) and the orbits.
// docs/edge_groups.md ("Tetrahedral cells") compares the counts with the paper's 4 and 9.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/edge_groups.h"   // EdgeTriple
#include "engine/group_bounds.h"  // GroupStats, GroupExtrema, kDefaultSamplesPerAxis
#include "engine/quality.h"       // Point3d

namespace eg::tet {

// The tetrahedral cells are eg::Cell::Bcc and eg::Cell::Kuhn (edgegroups.h); the functions
// below take no other.

using Tetrahedron = std::array<Point3d, 4>;

// BCC: (0,0,0), (1,0,0), (1/2,1/2,1/2), (1/2,-1/2,1/2) (lattice Z^3 u Z^3 + (1/2,1/2,1/2));
// edges 0-1 and 2-3 of length 1, the other four sqrt(3)/2.
// Kuhn: (0,0,0), (1,0,0), (1,1,0), (1,1,1) (lattice Z^3); the path 0-1-2-3 of unit edges,
// 0-2 and 1-3 face diagonals (sqrt 2), 0-3 the body diagonal (sqrt 3).
const Tetrahedron& tetrahedron(Cell cell) noexcept;

// Edge e joins vertices kEdgeVertices[e][0] < kEdgeVertices[e][1]; its cut parameter t
// runs from the first to the second.
inline constexpr std::array<std::array<int, 2>, 6> kEdgeVertices = {{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};
int edge_between(int a, int b) noexcept;  // either order; -1 when a == b or out of range

std::array<double, 6> edge_lengths(const Tetrahedron& tet);

// A permutation of the vertices that preserves every pairwise distance (so, a tetrahedron
// being rigid, the restriction of a unique isometry of space), and its action on edges.
struct Symmetry {
  std::array<int, 4> vertex;  // vertex i maps to vertex[i]
  std::array<int, 6> edge;    // edge e maps to edge[e] (its direction may reverse)
  int determinant = 1;        // +1 rotation, -1 reflection
};

// All vertex permutations that preserve the six distances (relative tolerance 1e-9), found
// by trying the 24 permutations; the identity first. Throws Error(InvalidArgument) for a
// flat tetrahedron.
std::vector<Symmetry> isometries(const Tetrahedron& tet);

// The symmetries of a lattice that map the tetrahedron onto itself: x -> A (x - c) + c with
// c the centroid and A one of the 48 signed permutation matrices (the point group of both
// lattices), kept when it permutes the vertices and c - A c is a lattice vector. A subgroup
// of isometries(tet).
enum class Lattice { Cubic, BodyCentredCubic };
Lattice lattice_of(Cell cell) noexcept;
std::vector<Symmetry> lattice_stabilizer(const Tetrahedron& tet, Lattice lattice);

enum class TripleKind { Star, Quad };

struct MtTriple {
  EdgeTriple edges;  // ascending
  TripleKind kind;
};

// The edge triples of Marching Tetrahedra triangles, from the 14 sign cases with a surface:
// three active edges give one triangle (a star), four give a quad and both of its
// triangulations (two triangles each). 16 triples, sorted by edges.
const std::vector<MtTriple>& mt_triples();

struct TetOrbit {
  TripleKind kind;
  std::vector<EdgeTriple> triples;  // sorted; the first is the group's representative
};

// The orbits of mt_triples() under the group (which must be closed under composition):
// stars first, then quad triples, each by its smallest triple.
std::vector<TetOrbit> triple_orbits(const std::vector<Symmetry>& group);

// The edge groups of the cell: triple_orbits(isometries(tetrahedron(cell))), numbered
// 0, 1, ... in that order.
const std::vector<TetOrbit>& edge_groups(Cell cell);

// The three vertices of a quad triple as a path a-b-c-d (a < d), or the star's centre
// followed by its three neighbours ascending.
std::array<int, 4> triple_vertices(const EdgeTriple& edges, TripleKind kind);

// "star at 0: 1, √3/2, √3/2 (angles 54.7°, 54.7°, 70.5°)", "path 0-2-1-3: √2, 1, √2
// (angles 45°, 45°)": the lengths along the path and the angles at its inner vertices.
std::string describe(Cell cell, const EdgeTriple& edges, TripleKind kind);

// The triangle family of a group: vertex i on edge representative[i] at parameter t_i.
// Statistics do not depend on the representative (an isometry permutes and flips the t_i).
GroupStats tet_group_bounds(Cell cell, int group, int samples_per_axis = kDefaultSamplesPerAxis,
                            GroupExtrema* where = nullptr);
std::vector<GroupStats> tet_groups_bounds(Cell cell, int samples_per_axis = kDefaultSamplesPerAxis);

// Radius ratio of group's triangle at t. Throws Error(InvalidArgument) for a bad group.
double tet_triangle_quality(Cell cell, int group, const std::array<double, 3>& t);

}  // namespace eg::tet
