#include "engine/cube_symmetry.h"

#include <algorithm>

#include "engine/cube.h"

namespace eg::cube {

int corner_at(int x, int y, int z) noexcept {
  for (int c = 0; c < 8; ++c)
    if (kCorner[c] == std::array<int, 3>{x, y, z}) return c;
  return -1;
}

int edge_between(int a, int b) noexcept {
  for (int e = 0; e < 12; ++e) {
    const auto& ends = kEdgeCorners[e];
    if ((ends[0] == a && ends[1] == b) || (ends[0] == b && ends[1] == a)) return e;
  }
  return -1;
}

namespace {

int permutation_parity(const std::array<int, 3>& p) {
  int inversions = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) inversions += p[i] > p[j];
  return inversions % 2 == 0 ? 1 : -1;
}

Symmetry make_symmetry(const std::array<int, 3>& axis, const std::array<int, 3>& sign) {
  Symmetry s{axis, sign, permutation_parity(axis) * sign[0] * sign[1] * sign[2], {}, {}};
  for (int c = 0; c < 8; ++c) {
    // Corner coordinates 0/1 become -1/+1 about the centre, so a sign flip is a reflection.
    std::array<int, 3> image{};
    for (int k = 0; k < 3; ++k) {
      const int u = 2 * kCorner[c][axis[k]] - 1;
      image[k] = (sign[k] * u + 1) / 2;
    }
    s.corner[c] = corner_at(image[0], image[1], image[2]);
  }
  for (int e = 0; e < 12; ++e)
    s.edge[e] = edge_between(s.corner[kEdgeCorners[e][0]], s.corner[kEdgeCorners[e][1]]);
  return s;
}

std::array<Symmetry, 48> build_symmetries() {
  std::array<Symmetry, 48> all{};
  std::array<int, 3> axis = {0, 1, 2};  // lexicographic order: the identity comes first
  int n = 0;
  do {
    for (int flips = 0; flips < 8; ++flips) {
      const std::array<int, 3> sign = {(flips & 1) ? -1 : 1, (flips & 2) ? -1 : 1,
                                       (flips & 4) ? -1 : 1};
      all[n++] = make_symmetry(axis, sign);
    }
  } while (std::next_permutation(axis.begin(), axis.end()));
  return all;
}

}  // namespace

const std::array<Symmetry, 48>& symmetries() {
  static const std::array<Symmetry, 48> all = build_symmetries();
  return all;
}

}  // namespace eg::cube
