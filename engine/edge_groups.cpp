#include "engine/edge_groups.h"

#include <algorithm>
#include <string>

#include "edgegroups/edgegroups.h"
#include "engine/cube.h"
#include "engine/cube_symmetry.h"

namespace eg {

namespace {

EdgeTriple sorted(int a, int b, int c) {
  EdgeTriple t = {a, b, c};
  std::sort(t.begin(), t.end());
  return t;
}

bool on_common_face(int a, int b) {
  for (int f = 0; f < 6; ++f) {
    const unsigned mask = cube::face_edges(f);
    if (((mask >> a) & 1u) && ((mask >> b) & 1u)) return true;
  }
  return false;
}

void check_triple(int e0, int e1, int e2) {
  for (int e : {e0, e1, e2})
    if (e < 0 || e >= 12)
      throw Error(ErrorCode::InvalidArgument, "edge index " + std::to_string(e) + " is not in 0..11");
  if (e0 == e1 || e1 == e2 || e0 == e2)
    throw Error(ErrorCode::InvalidArgument, "an edge triple needs three distinct edges");
}

std::vector<TripleOrbit> build_orbits() {
  const auto& syms = cube::symmetries();
  std::vector<EdgeTriple> all;
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b)
      for (int c = b + 1; c < 12; ++c) all.push_back({a, b, c});

  // The group acts on triples; an orbit is the set of images of its first member.
  std::vector<bool> seen(all.size(), false);
  std::vector<TripleOrbit> orbits;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (seen[i]) continue;
    TripleOrbit orbit;
    for (const auto& s : syms) {
      const EdgeTriple image = sorted(s.edge[all[i][0]], s.edge[all[i][1]], s.edge[all[i][2]]);
      const auto at = std::lower_bound(all.begin(), all.end(), image) - all.begin();
      if (!seen[at]) {
        seen[at] = true;
        orbit.triples.push_back(image);
      }
    }
    std::sort(orbit.triples.begin(), orbit.triples.end());
    const EdgeTriple& first = orbit.triples.front();
    orbit.group = group_of_shape(triple_shape(first[0], first[1], first[2]));
    orbits.push_back(std::move(orbit));
  }
  // Groups 0..7 first, the face triples (kFaceTriple = -1) last.
  std::sort(orbits.begin(), orbits.end(), [](const TripleOrbit& x, const TripleOrbit& y) {
    const auto key = [](int g) { return g < 0 ? kEdgeGroupCount : g; };
    return key(x.group) < key(y.group);
  });
  return orbits;
}

using GroupTable = std::array<std::array<std::array<signed char, 12>, 12>, 12>;

GroupTable build_table() {
  GroupTable table{};
  for (auto& plane : table)
    for (auto& row : plane) row.fill(static_cast<signed char>(kFaceTriple));
  for (const auto& orbit : edge_triple_orbits())
    for (const auto& t : orbit.triples) {
      std::array<int, 3> p = t;
      do {  // every order of the triple
        table[p[0]][p[1]][p[2]] = static_cast<signed char>(orbit.group);
      } while (std::next_permutation(p.begin(), p.end()));
    }
  return table;
}

}  // namespace

TripleShape triple_shape(int e0, int e1, int e2) {
  check_triple(e0, e1, e2);
  const std::array<int, 3> e = {e0, e1, e2};
  TripleShape shape;
  std::array<bool, 8> corner_used{};
  std::array<bool, 3> axis_used{};
  int distinct_corners = 0;
  for (int i = 0; i < 3; ++i) {
    for (int c : cube::kEdgeCorners[e[i]])
      if (!corner_used[c]) corner_used[c] = true, ++distinct_corners;
    axis_used[cube::kEdgeAxis[e[i]]] = true;
    for (int j = i + 1; j < 3; ++j) shape.face_pairs += on_common_face(e[i], e[j]);
  }
  shape.shared_corners = 6 - distinct_corners;
  shape.directions = axis_used[0] + axis_used[1] + axis_used[2];
  return shape;
}

int group_of_shape(const TripleShape& s) {
  switch (s.shared_corners) {
    case 2:  // connected: all three at a corner, a zigzag, or a U on one face
      if (s.directions == 2) return kFaceTriple;
      if (s.face_pairs == 3) return 0;  // three edges meeting at one corner
      if (s.face_pairs == 2) return 2;  // non-planar zigzag, one edge per direction
      break;
    case 1:  // an L plus an edge disjoint from it
      if (s.directions == 3) return 6;  // the extra edge is in the third direction
      if (s.face_pairs == 2) return 1;  // parallel to a leg, sharing a face with it
      if (s.face_pairs == 1) return 3;  // parallel to a leg, diagonally opposite it
      break;
    case 0:  // three pairwise disjoint edges
      if (s.directions == 1) return 4;  // three parallel edges
      if (s.directions == 2) return 5;  // a face's parallel pair + one on the opposite face
      if (s.directions == 3) return 7;  // pairwise skew, mutually perpendicular
      break;
  }
  throw Error(ErrorCode::Internal, "no edge triple has this shape");
}

const std::vector<TripleOrbit>& edge_triple_orbits() {
  static const std::vector<TripleOrbit> orbits = build_orbits();
  return orbits;
}

int edge_group(int e0, int e1, int e2) {
  static const GroupTable table = build_table();
  if (static_cast<unsigned>(e0) >= 12 || static_cast<unsigned>(e1) >= 12 ||
      static_cast<unsigned>(e2) >= 12 || e0 == e1 || e1 == e2 || e0 == e2)
    check_triple(e0, e1, e2);  // throws with the reason
  return table[e0][e1][e2];
}

EdgeTriple group_representative(int group) {
  if (group < 0 || group >= kEdgeGroupCount)
    throw Error(ErrorCode::InvalidArgument, "edge group " + std::to_string(group) + " is not in 0..7");
  for (const auto& orbit : edge_triple_orbits())
    if (orbit.group == group) return orbit.triples.front();
  throw Error(ErrorCode::Internal, "edge group " + std::to_string(group) + " has no orbit");
}

}  // namespace eg
