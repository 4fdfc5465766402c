// The unit cube's numbering, shared by the case tables, the kernel and the edge-group
// analysis (Bourke's convention; docs/paper_notes.md §1).
#pragma once

#include <array>
#include <cstdint>

namespace eg::cube {

// Corner i at (x, y, z) offsets.
inline constexpr std::array<std::array<int, 3>, 8> kCorner = {{
    {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};

// Edge e runs from corner kEdgeCorners[e][0] to kEdgeCorners[e][1].
inline constexpr std::array<std::array<int, 2>, 12> kEdgeCorners = {{
    {0, 1}, {1, 2}, {3, 2}, {0, 3}, {4, 5}, {5, 6}, {7, 6}, {4, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};

// Axis of edge e (0 = x, 1 = y, 2 = z) and the offset of its lower corner: the grid
// edge is (cell + kEdgeOrigin[e]) -> (cell + kEdgeOrigin[e] + unit(kEdgeAxis[e])).
inline constexpr std::array<int, 12> kEdgeAxis = {0, 1, 0, 1, 0, 1, 0, 1, 2, 2, 2, 2};
inline constexpr std::array<std::array<int, 3>, 12> kEdgeOrigin = {{
    {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0, 0, 1},
    {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}};

// Bit mask of the 12 edges that are active for a case (one end below, one not).
constexpr std::uint16_t active_edges(int case_index) {
  std::uint16_t mask = 0;
  for (int e = 0; e < 12; ++e) {
    const bool a = (case_index >> kEdgeCorners[e][0]) & 1;
    const bool b = (case_index >> kEdgeCorners[e][1]) & 1;
    if (a != b) mask = static_cast<std::uint16_t>(mask | (1u << e));
  }
  return mask;
}

// The six faces as corner quadruples (in cyclic order) — a triangle whose three edges
// lie on one face is flat in that face and never legal.
inline constexpr std::array<std::array<int, 4>, 6> kFaceCorners = {{
    {0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 2, 6, 5}}};

// Bit mask of the four edges of face f.
constexpr std::uint16_t face_edges(int f) {
  std::uint16_t mask = 0;
  for (int e = 0; e < 12; ++e) {
    int on = 0;
    for (int c : kFaceCorners[f])
      on += (kEdgeCorners[e][0] == c) + (kEdgeCorners[e][1] == c);
    if (on == 2) mask = static_cast<std::uint16_t>(mask | (1u << e));
  }
  return mask;
}

}  // namespace eg::cube
