// The 48 symmetries of the cube (6 axis permutations x 8 sign flips), computed as signed
// permutation matrices and turned into permutations of the corners and edges of
// engine/cube.h. Nothing here is typed in: the edge-group analysis relies on it.
#pragma once

#include <array>

namespace eg::cube {

struct Symmetry {
  // Acting on a point u relative to the cube centre: u'[k] = sign[k] * u[axis[k]].
  std::array<int, 3> axis;
  std::array<int, 3> sign;
  int determinant;            // +1 rotation, -1 reflection
  std::array<int, 8> corner;  // corner i maps to corner[i]
  std::array<int, 12> edge;   // edge e maps to edge[e] (directions may reverse)
};

// All 48 symmetries, the identity first. Computed once, on first use.
const std::array<Symmetry, 48>& symmetries();

// The corner at (x, y, z) in {0, 1}^3, and the edge joining corners a and b (either
// order); -1 when there is none.
int corner_at(int x, int y, int z) noexcept;
int edge_between(int a, int b) noexcept;

}  // namespace eg::cube
