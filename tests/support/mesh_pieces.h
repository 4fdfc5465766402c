// A mesh cut into the pieces an out-of-core extraction would deliver to a MeshSink, for
// the sink tests. Header-only: used by tests/test_mesh_sink.cpp and tests/test_draco.cpp.
#pragma once

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg::test {

struct PiecedMesh {
  Mesh mesh;                      // the input with its triangles reordered piece by piece
  std::vector<MeshPiece> pieces;  // views into `mesh`; appended in order they give `mesh`
};

// Cuts the vertex ids into `count` runs of about equal length; each triangle goes to the
// piece of its highest vertex id (the first piece it may come in), in its input order.
// The first pieces usually carry vertices but no triangles.
inline PiecedMesh cut_into_pieces(const Mesh& input, std::size_t count) {
  PiecedMesh out;
  const std::size_t vertices = input.vertex_count(), triangles = input.triangle_count();
  std::vector<std::uint64_t> first(count + 1);
  for (std::size_t k = 0; k <= count; ++k) first[k] = vertices * k / count;
  auto piece_of = [&](std::size_t f) {
    const std::uint32_t* t = &input.triangles[3 * f];
    const std::uint32_t top = std::max({t[0], t[1], t[2]});
    return static_cast<std::size_t>(std::upper_bound(first.begin(), first.end(), top) - first.begin()) - 1;
  };
  std::vector<std::size_t> order(triangles), piece(triangles);
  for (std::size_t f = 0; f < triangles; ++f) piece[f] = piece_of(f);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return piece[a] < piece[b]; });

  out.mesh.positions = input.positions;
  out.mesh.normals = input.normals;
  out.mesh.values = input.values;
  const bool groups = !input.face_groups.empty();
  for (std::size_t f : order) {
    out.mesh.triangles.insert(out.mesh.triangles.end(), &input.triangles[3 * f], &input.triangles[3 * f] + 3);
    if (groups) out.mesh.face_groups.push_back(input.face_groups[f]);
  }
  std::size_t next_triangle = 0;
  for (std::size_t k = 0; k < count; ++k) {
    MeshPiece p;
    p.first_vertex = first[k];
    p.vertex_count = static_cast<std::size_t>(first[k + 1] - first[k]);
    p.positions = out.mesh.positions.data() + 3 * first[k];
    p.normals = out.mesh.normals.empty() ? nullptr : out.mesh.normals.data() + 3 * first[k];
    p.values = out.mesh.values.empty() ? nullptr : out.mesh.values.data() + first[k];
    std::size_t end = next_triangle;
    while (end < triangles && piece[order[end]] == k) ++end;
    p.triangle_count = end - next_triangle;
    p.triangles = out.mesh.triangles.data() + 3 * next_triangle;
    p.face_groups = groups ? out.mesh.face_groups.data() + next_triangle : nullptr;
    next_triangle = end;
    out.pieces.push_back(p);
  }
  return out;
}

// Appends every piece, then finishes.
inline void stream_to(MeshSink& sink, const PiecedMesh& pieced) {
  for (const MeshPiece& p : pieced.pieces) sink.append(p);
  sink.finish();
}

}  // namespace eg::test
