#include "engine/mesh_crop.h"

#include <limits>
#include <vector>

#include "engine/grid_keys.h"

namespace eg {

void crop_to_cells(Mesh& mesh, Buffer<std::uint64_t>& vertex_edges, Buffer<std::uint64_t>& triangle_cells,
                   const Dims& grid, const Dims& lo, const Dims& hi) {
  const std::size_t triangles = mesh.triangle_count(), vertices = mesh.vertex_count();
  if (triangle_cells.size() != triangles)
    throw Error(ErrorCode::Internal, "crop_to_cells: one cell per triangle expected");
  constexpr std::uint32_t kDropped = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> renumber(vertices, kDropped);
  std::size_t kept = 0;
  for (std::size_t t = 0; t < triangles; ++t) {
    std::int64_t c[3];
    decode_cell(triangle_cells[t], grid, c);
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && c[a] >= lo[a] && c[a] <= hi[a];
    if (!inside) continue;
    for (int k = 0; k < 3; ++k) {
      mesh.triangles[3 * kept + k] = mesh.triangles[3 * t + k];
      renumber[mesh.triangles[3 * t + k]] = 0;  // used
    }
    if (!mesh.face_groups.empty()) mesh.face_groups[kept] = mesh.face_groups[t];
    triangle_cells[kept] = triangle_cells[t];
    ++kept;
  }
  mesh.triangles.resize(3 * kept);
  triangle_cells.resize(kept);
  if (!mesh.face_groups.empty()) mesh.face_groups.resize(kept);

  std::uint32_t next = 0;
  for (std::size_t v = 0; v < vertices; ++v) {
    if (renumber[v] == kDropped) continue;
    renumber[v] = next;
    for (int k = 0; k < 3; ++k) mesh.positions[3 * next + k] = mesh.positions[3 * v + k];
    if (!mesh.normals.empty())
      for (int k = 0; k < 3; ++k) mesh.normals[3 * next + k] = mesh.normals[3 * v + k];
    if (!mesh.values.empty()) mesh.values[next] = mesh.values[v];
    if (!vertex_edges.empty()) vertex_edges[next] = vertex_edges[v];
    ++next;
  }
  mesh.positions.resize(3 * std::size_t(next));
  if (!mesh.normals.empty()) mesh.normals.resize(3 * std::size_t(next));
  if (!mesh.values.empty()) mesh.values.resize(next);
  if (!vertex_edges.empty()) vertex_edges.resize(next);
  for (std::uint32_t& i : mesh.triangles) i = renumber[i];
}

}  // namespace eg
