// The dynamic table's choice (CaseTable::dynamic): which legal triangulation of one case
// polygon to use for the actual corner positions. One function for the Marching Cubes
// kernel and the repair pass (engine/repair.h), so that a cell re-triangulated after its
// vertices moved gets exactly the triangles the kernel would have given it.
#pragma once

#include <cmath>
#include <cstddef>

#include "engine/case_polygons.h"
#include "engine/case_table.h"
#include "engine/quality.h"

namespace eg {

struct TriangulationChoice {
  std::size_t index = 0;  // into polygon_triangulations(polygon.size)
  double worst = 1.0;     // its worst radius ratio (1 for a polygon of three corners: no choice is made)
};

// The legal triangulation of `polygon` with the best worst radius ratio for the corner
// positions p[0 .. polygon.size) (polygon boundary order); ties go to the first in
// polygon_triangulations order. A triangle has no choice: index 0, worst left at 1 so
// that triangles cost nothing (callers wanting its quality measure it themselves).
inline TriangulationChoice best_triangulation(const CaseTable::Polygon& polygon, const Point3d* p) {
  TriangulationChoice best;
  if (polygon.size <= 3) return best;
  // Every side and diagonal once: the candidates share them.
  double d[CaseTable::kMaxPolygonSize][CaseTable::kMaxPolygonSize];
  for (int i = 0; i < polygon.size; ++i)
    for (int j = i + 1; j < polygon.size; ++j) {
      const double dx = p[i][0] - p[j][0], dy = p[i][1] - p[j][1], dz = p[i][2] - p[j][2];
      d[i][j] = d[j][i] = std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  const auto& candidates = polygon_triangulations(polygon.size);
  double best_q = -1.0;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (!(polygon.legal >> k & 1)) continue;
    double worst = 2.0;
    for (const LocalTriangle& t : candidates[k])
      worst = std::min(worst, radius_ratio_from_sides(d[t[1]][t[2]], d[t[2]][t[0]], d[t[0]][t[1]]));
    if (worst > best_q) best_q = worst, best.index = k;
  }
  best.worst = best_q;
  return best;
}

}  // namespace eg
