#include "engine/dynamic_triangulation.h"

#include <algorithm>

namespace eg {

const PolygonSides& polygon_sides(int n) {
  static const std::array<PolygonSides, kMaxPolygonSize + 1> all = [] {
    std::array<PolygonSides, kMaxPolygonSize + 1> a;
    for (int m = 4; m <= kMaxPolygonSize; ++m) {
      PolygonSides& s = a[std::size_t(m)];
      int id[kMaxPolygonSize][kMaxPolygonSize];
      for (int i = 0; i < m; ++i)
        for (int j = i + 1; j < m; ++j) {
          id[i][j] = id[j][i] = s.pairs;
          s.pair[std::size_t(s.pairs++)] = {std::uint8_t(i), std::uint8_t(j)};
        }
      for (const LocalTriangle& t : triangulation_index(m).triangles)
        s.triangle_sides.push_back({std::uint8_t(id[t[1]][t[2]]), std::uint8_t(id[t[2]][t[0]]), std::uint8_t(id[t[0]][t[1]])});
      const TriangulationIndex& index = triangulation_index(m);
      for (int i = 0; i < m - 2; ++i)
        for (const std::uint8_t k : s.triangle_sides[index.uses[0][std::size_t(i)]]) s.first_pairs.push_back(k);
      std::sort(s.first_pairs.begin(), s.first_pairs.end());
      s.first_pairs.erase(std::unique(s.first_pairs.begin(), s.first_pairs.end()), s.first_pairs.end());
    }
    return a;
  }();
  if (n < 4 || n > kMaxPolygonSize) throw Error(ErrorCode::InvalidArgument, "polygon size out of range");
  return all[std::size_t(n)];
}

}  // namespace eg
