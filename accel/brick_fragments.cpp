#include "accel/brick_fragments.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <charconv>

namespace eg {

BrickFragments encode_brick_fragments(const Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                                      const std::vector<BrickTriangles>& bricks, const BrickGrid& grid,
                                      const io::PrecomputedGrid& target, int threads,
                                      const std::string& path) {
  std::vector<std::uint64_t> first(bricks.size() + 1, 0);  // each brick's first triangle
  for (std::size_t i = 0; i < bricks.size(); ++i) first[i + 1] = first[i] + bricks[i].triangles;
  if (first.back() != mesh.triangle_count())
    throw Error(ErrorCode::Internal, "the bricks' triangle counts do not add up to the mesh's");
  if (vertex_edges.size() != mesh.vertex_count())
    throw Error(ErrorCode::Internal, "a grid edge is needed for every vertex of the mesh");
  std::vector<std::string> encoded(bricks.size());
  tbb::task_arena arena(std::max(1, threads));
  arena.execute([&] {
    tbb::parallel_for(std::size_t(0), bricks.size(), [&](std::size_t i) {
      if (bricks[i].triangles == 0) return;
      encoded[i] = io::encode_fragment(target, grid.coords(bricks[i].brick), mesh.positions.data(),
                                       vertex_edges.data(), mesh.triangles.data() + 3 * first[i], bricks[i].triangles, path);
    });
  });
  // Encoded in the order given (the run's), written in the manifest's.
  std::vector<io::FragmentEntry> entries;
  std::vector<std::size_t> of_entry;  // the brick of each entry
  for (std::size_t i = 0; i < bricks.size(); ++i) {
    if (bricks[i].triangles == 0) continue;
    if (encoded[i].size() > UINT32_MAX) throw Error(ErrorCode::Unsupported, "a mesh fragment over 4 GiB");
    entries.push_back({grid.coords(bricks[i].brick), std::uint32_t(encoded[i].size())});
    of_entry.push_back(i);
  }
  BrickFragments out;
  for (const std::size_t e : io::zcurve_order(entries)) {
    out.entries.push_back(entries[e]);
    out.bricks.push_back(bricks[of_entry[e]].brick);
    out.bytes += encoded[of_entry[e]];
  }
  return out;
}

std::string pieces_label(double isovalue, const std::string& input) {
  char text[64];
  const auto end = std::to_chars(text, text + sizeof text, isovalue).ptr;
  const std::size_t slash = input.rfind('/');
  return "isosurface " + std::string(text, end) + " of " + (slash == std::string::npos ? input : input.substr(slash + 1));
}

}  // namespace eg
