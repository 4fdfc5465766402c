#include "engine/repair_cells.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <numeric>
#include <string>

#include "engine/cube.h"

namespace eg::repair {
namespace {

// Cube edge number of the grid edge along axis whose lower end is at offset o of the cell.
int edge_number(int axis, const std::int64_t o[3]) {
  for (int e = 0; e < 12; ++e)
    if (cube::kEdgeAxis[e] == axis && cube::kEdgeOrigin[e][0] == o[0] && cube::kEdgeOrigin[e][1] == o[1] &&
        cube::kEdgeOrigin[e][2] == o[2])
      return e;
  return -1;
}

[[noreturn]] void mismatch(std::uint64_t cell, const char* what) {
  throw Error(ErrorCode::InvalidArgument,
              "repair: the mesh does not match the field at cell " + std::to_string(cell) + ": " + what);
}

}  // namespace

int cells_around(const GridEdge& edge, const Dims& grid, std::uint64_t cells[4], int edge_in_cell[4]) {
  const int b = (edge.axis + 1) % 3, c = (edge.axis + 2) % 3;
  int n = 0;
  // Ascending ids: the axis of larger stride varies slowest.
  const int slow = std::max(b, c), fast = std::min(b, c);
  for (int ds = -1; ds <= 0; ++ds)
    for (int df = -1; df <= 0; ++df) {
      std::int64_t q[3] = {edge.p[0], edge.p[1], edge.p[2]};
      q[slow] += ds;
      q[fast] += df;
      bool inside = true;
      for (int a = 0; a < 3; ++a) inside &= q[a] >= 0 && q[a] + 1 < grid[a];
      if (!inside) continue;
      const std::int64_t o[3] = {edge.p[0] - q[0], edge.p[1] - q[1], edge.p[2] - q[2]};
      cells[n] = cell_id(grid, q);
      edge_in_cell[n] = edge_number(edge.axis, o);
      ++n;
    }
  return n;
}

TrianglesByCell::TrianglesByCell(const Buffer<std::uint64_t>& triangle_cells) : cells_(triangle_cells) {
  if (std::is_sorted(cells_.begin(), cells_.end())) return;
  order_.resize(cells_.size());
  std::iota(order_.begin(), order_.end(), std::uint64_t(0));
  tbb::parallel_sort(order_.begin(), order_.end(), [&](std::uint64_t a, std::uint64_t b) {
    return cells_[a] != cells_[b] ? cells_[a] < cells_[b] : a < b;
  });
}

int TrianglesByCell::find(std::uint64_t cell, std::uint64_t out[CaseTable::kMaxTriangles]) const {
  int n = 0;
  auto put = [&](std::uint64_t t) {
    if (n == CaseTable::kMaxTriangles) mismatch(cell, "more triangles than a case has");
    out[n++] = t;
  };
  if (order_.empty()) {
    const auto range = std::equal_range(cells_.begin(), cells_.end(), cell);
    for (auto it = range.first; it != range.second; ++it) put(std::uint64_t(it - cells_.begin()));
  } else {
    auto it = std::lower_bound(order_.begin(), order_.end(), cell,
                               [&](std::uint64_t t, std::uint64_t c) { return cells_[t] < c; });
    for (; it != order_.end() && cells_[*it] == cell; ++it) put(*it);
  }
  return n;
}

RepairCell load_cell(std::uint64_t id, const Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                     const TrianglesByCell& by_cell, const CaseTable& table, double isovalue,
                     const SampleField& field) {
  const Dims grid = field.dims();
  RepairCell cell;
  cell.id = id;
  decode_cell(id, grid, cell.corner);
  for (int i = 0; i < 8; ++i) {
    const auto& k = cube::kCorner[i];
    const double v = field.value(cell.corner[0] + k[0], cell.corner[1] + k[1], cell.corner[2] + k[2]);
    if (!(v == v)) mismatch(id, "a corner sample is NaN");
    cell.values[i] = v;
    cell.case_index |= int(v < isovalue) << i;  // Bourke's rule, as the kernel classifies
  }
  const auto& f = cell.values;  // f000 f100 f110 f010 f001 f101 f111 f011
  cell.trilinear = {f[0],
                    f[1] - f[0],
                    f[3] - f[0],
                    f[4] - f[0],
                    f[2] - f[1] - f[3] + f[0],
                    f[5] - f[1] - f[4] + f[0],
                    f[7] - f[3] - f[4] + f[0],
                    f[6] - f[2] - f[5] - f[7] + f[1] + f[3] + f[4] - f[0]};
  cell.slot_count = by_cell.find(id, cell.slots.data());
  if (cell.slot_count != table.triangle_count[cell.case_index]) mismatch(id, "not the case's number of triangles");
  cell.vertex.fill(kNoVertex);
  for (int s = 0; s < cell.slot_count; ++s)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.triangles[3 * cell.slots[s] + k];
      const GridEdge e = decode_edge(vertex_edges[v], grid);
      const std::int64_t o[3] = {e.p[0] - cell.corner[0], e.p[1] - cell.corner[1], e.p[2] - cell.corner[2]};
      const bool in_cell = o[0] >= 0 && o[0] <= 1 && o[1] >= 0 && o[1] <= 1 && o[2] >= 0 && o[2] <= 1;
      const int edge = in_cell ? edge_number(e.axis, o) : -1;
      if (edge < 0) mismatch(id, "a triangle's vertex is not on one of its edges");
      cell.vertex[std::size_t(edge)] = v;
    }
  for (int i = 0; i < table.polygon_count[cell.case_index]; ++i) {
    const CaseTable::Polygon& poly = table.polygons[cell.case_index][i];
    for (int k = 0; k < poly.size; ++k)
      if (cell.vertex[std::size_t(poly.edges[k])] == kNoVertex) mismatch(id, "an active edge has no vertex");
  }
  return cell;
}

bool folded(const RepairCell& cell, const Vec3& spacing, const Vec3& origin, const Point3d& a, const Point3d& b,
            const Point3d& c) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
  double t[3];  // the centroid in the cell's unit coordinates
  for (int k = 0; k < 3; ++k) {
    const double centre = (a[k] + b[k] + c[k]) / 3.0;
    t[k] = std::clamp((centre - origin[k]) / spacing[k] - double(cell.corner[k]), 0.0, 1.0);
  }
  const auto& k = cell.trilinear;
  const double g[3] = {k[1] + k[4] * t[1] + k[5] * t[2] + k[7] * t[1] * t[2],
                       k[2] + k[4] * t[0] + k[6] * t[2] + k[7] * t[0] * t[2],
                       k[3] + k[5] * t[0] + k[6] * t[1] + k[7] * t[0] * t[1]};
  double dot = 0;
  for (int a2 = 0; a2 < 3; ++a2) dot += n[a2] * g[a2] / spacing[a2];
  return dot > 0;
}

}  // namespace eg::repair
