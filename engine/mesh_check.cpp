#include "engine/mesh_check.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstdint>

namespace eg {

void check_mesh(const Mesh& mesh, const std::string& context) {
  auto bad = [&](const std::string& what) { throw Error(ErrorCode::InvalidArgument, context + ": " + what); };
  if (mesh.positions.size() % 3 != 0) bad("positions is not a multiple of 3 floats");
  if (mesh.triangles.size() % 3 != 0) bad("triangles is not a multiple of 3 indices");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()) bad("normals must be empty or one per vertex");
  if (!mesh.face_groups.empty() && mesh.face_groups.size() != mesh.triangle_count())
    bad("face groups must be empty or one per triangle");
  if (!mesh.values.empty() && mesh.values.size() != mesh.vertex_count()) bad("values must be empty or one per vertex");
  if (mesh.vertex_count() > UINT32_MAX) bad("more than 2^32 - 1 vertices");
  const std::uint32_t max_index = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 1 << 16), std::uint32_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::uint32_t m) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) m = std::max(m, mesh.triangles[i]);
        return m;
      },
      [](std::uint32_t a, std::uint32_t b) { return std::max(a, b); });
  if (!mesh.triangles.empty() && max_index >= mesh.vertex_count())
    bad("a triangle uses vertex " + std::to_string(max_index) + " but the mesh has " +
        std::to_string(mesh.vertex_count()) + " vertices");
}

}  // namespace eg
