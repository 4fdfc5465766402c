// One Draco fragment per brick (io/precomputed_mesh.h): the bricks of an out-of-core
// extraction, encoded in parallel, for `edgegroups extract --pieces` and for each rank of
// `edgegroups-mpi extract --pieces` (which encodes its own run of bricks).
#pragma once

#include <string>
#include <vector>

#include "accel/pipeline.h"
#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "io/precomputed_mesh.h"

namespace eg {

struct BrickFragments {
  std::vector<io::FragmentEntry> entries;  // bricks with triangles, in Z-curve order (io::zcurve_order)
  std::vector<std::int64_t> bricks;        // their indices in the whole grid
  std::string bytes;                       // the fragments, concatenated
};

// The fragments of `mesh`, whose triangles come brick after brick as `bricks` says
// (BrickRun::brick_triangles, in any order of the bricks: Morton, or slabs with the
// repair pass; `grid`: the whole grid's bricks) and whose vertices lie on
// the grid edges `vertex_edges` (BrickRun::vertex_edges), encoded on `threads`
// threads; the result does not depend on their number. Bricks without triangles have
// no fragment. `path` names the output in errors.
BrickFragments encode_brick_fragments(const Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                                      const std::vector<BrickTriangles>& bricks, const BrickGrid& grid,
                                      const io::PrecomputedGrid& target, int threads,
                                      const std::string& path);

// The label of the mesh's segment: "isosurface V of INPUT".
std::string pieces_label(double isovalue, const std::string& input);

}  // namespace eg
