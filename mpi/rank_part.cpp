#include "mpi/rank_part.h"

#include <limits>

namespace eg::mpi {

MeshPiece RankPart::piece() const {
  MeshPiece p;
  p.first_vertex = first_vertex;
  p.vertex_count = vertex_count();
  p.positions = positions.data();
  p.normals = normals.empty() ? nullptr : normals.data();
  p.triangle_count = triangle_count();
  p.triangles = triangles.data();
  p.face_groups = face_groups.empty() ? nullptr : face_groups.data();
  return p;
}

RankPart rank_part(const Mesh& local, const RankWeld& weld, std::uint64_t first_vertex, std::uint64_t first_triangle,
                   std::uint64_t total_vertices, std::uint64_t total_triangles) {
  if (total_vertices > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::Unsupported, "the mesh would have more than 2^32 - 1 vertices");
  RankPart part;
  part.first_vertex = first_vertex;
  part.first_triangle = first_triangle;
  part.total_vertices = total_vertices;
  part.total_triangles = total_triangles;
  const bool normals = !local.normals.empty();
  part.positions.reserve(3 * weld.own_vertices());
  if (normals) part.normals.reserve(3 * weld.own_vertices());
  for (std::size_t v = 0; v < local.vertex_count(); ++v) {
    if (!weld.owns(v)) continue;
    part.positions.insert(part.positions.end(), &local.positions[3 * v], &local.positions[3 * v] + 3);
    if (normals) part.normals.insert(part.normals.end(), &local.normals[3 * v], &local.normals[3 * v] + 3);
  }
  part.triangles.resize(local.triangles.size());
  for (std::size_t i = 0; i < local.triangles.size(); ++i)
    part.triangles[i] = std::uint32_t(weld.global_id(local.triangles[i]));
  part.face_groups = local.face_groups;
  return part;
}

}  // namespace eg::mpi
