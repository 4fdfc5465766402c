// One rank's share of the job's welded mesh, in global ids: the vertices it owns (in
// order: [first_vertex, first_vertex + vertex_count)) and the triangles of its bricks
// (in order, from first_triangle). The ranks' parts, concatenated in rank order, are the
// single-process out-of-core mesh.
#pragma once

#include <cstdint>

#include "edgegroups/edgegroups.h"
#include "mpi/rank_weld.h"

namespace eg::mpi {

struct RankPart {
  std::uint64_t first_vertex = 0, first_triangle = 0;
  std::uint64_t total_vertices = 0, total_triangles = 0;  // the whole job's
  Buffer<float> positions, normals;                       // normals: empty or 3 per vertex
  Buffer<std::uint32_t> triangles;                        // global ids
  Buffer<std::uint8_t> face_groups;                       // empty or 1 per triangle

  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t triangle_count() const { return triangles.size() / 3; }
  MeshPiece piece() const;
};

// The part of `local` (this rank's welded mesh, with weld.exchange() done) that the
// rank owns, in global ids. Throws Error(Unsupported) beyond 2^32 - 1 vertices.
RankPart rank_part(const Mesh& local, const RankWeld& weld, std::uint64_t first_vertex, std::uint64_t first_triangle,
                   std::uint64_t total_vertices, std::uint64_t total_triangles);

}  // namespace eg::mpi
