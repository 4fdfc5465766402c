// Edge groups (Dietrich et al. 2008, Section 3.1): the classes of three distinct cube
// edges under the cube's 48 symmetries. A Marching Cubes triangle has one vertex on
// each of three edges, so its edge group bounds its shape. Of the 9 classes of the 220
// triples, one ("U": three edges of one face) is flat and never a triangle; the other 8
// are numbered as in the paper (docs/edge_groups.md explains how that was verified).
#pragma once

#include <array>
#include <vector>

namespace eg {

inline constexpr int kEdgeGroupCount = 8;
inline constexpr int kFaceTriple = -1;  // three edges of one face: no group

// The group (0..7) of three distinct edges of engine/cube.h, in any order, or
// kFaceTriple. O(1): a 12^3 table built on first use. Throws Error(InvalidArgument)
// when an edge is outside 0..11 or two edges are equal.
int edge_group(int e0, int e1, int e2);

// What the groups are made of, computed from the edges alone; invariant under the
// cube's symmetries. Each group has its own shape (tests check this against the orbits).
struct TripleShape {
  int shared_corners = 0;  // 6 - distinct endpoints: 0 independent, 1 an L + one, 2 connected
  int directions = 0;      // distinct axes among the three edges (1..3)
  int face_pairs = 0;      // pairs of edges that lie on a common face (0..3)
  bool operator==(const TripleShape& o) const {
    return shared_corners == o.shared_corners && directions == o.directions &&
           face_pairs == o.face_pairs;
  }
};
TripleShape triple_shape(int e0, int e1, int e2);

// The paper's group for a shape (docs/paper_notes.md §2), kFaceTriple for a U.
// Throws Error(Internal) for a shape that no triple has.
int group_of_shape(const TripleShape& shape);

using EdgeTriple = std::array<int, 3>;  // ascending edge indices

struct TripleOrbit {
  int group = kFaceTriple;
  std::vector<EdgeTriple> triples;  // ascending, lexicographically sorted
};

// The orbits of the 220 triples under cube::symmetries(), computed by closure, each
// labelled by group_of_shape of its first triple. Ordered: groups 0..7, then the U.
const std::vector<TripleOrbit>& edge_triple_orbits();

// The lexicographically smallest triple of a group (0..7): the analysis' representative.
EdgeTriple group_representative(int group);

}  // namespace eg
