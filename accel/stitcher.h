// Welds brick meshes into one mesh: exactly one output vertex per active grid edge.
// Bricks share the grid edges on their common faces; both compute the same vertex
// (engine/vertex_placement.h), and the first brick in the global brick order
// (accel/brick_order.h) that has it gives it its global id. Only edges on brick seams
// are remembered, and each is forgotten once every brick sharing it has been stitched,
// so memory follows the seams in flight, not the mesh.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "accel/brick_order.h"
#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "engine/tet_lattice.h"
#include "engine/topology.h"

namespace eg {

class Stitcher {
 public:
  // `topology`, when given, receives every piece with the seam vertices that stay open
  // and those that close (engine/topology.h), so the mesh's topology is counted as it
  // streams. Face groups go to the sink only when `face_groups` is set.
  // Bricks come in `order` (accel/brick_order.h). With `lattice` (Marching Tetrahedra),
  // the vertices' keys are lattice edge keys and a key's bricks those of
  // engine/lattice_bricks.h; without, grid edge keys of cube cells.
  Stitcher(const BrickGrid& grid, MeshSink& sink, bool face_groups, TopologyTally* topology = nullptr,
           BrickOrder order = BrickOrder::Morton, const tet::TetLattice* lattice = nullptr)
      : grid_(grid), sink_(sink), face_groups_(face_groups), topology_(topology), order_(order), lattice_(lattice) {}

  // Adds the mesh of one brick (with values when it has them), whose vertex i lies on
  // grid (or lattice) edge vertex_edges[i] (engine/grid_keys.h). Bricks must come in the constructor's
  // order (accel/brick_order.h), possibly with gaps (a run of it). Passes the brick's
  // new vertices and its triangles, in global ids, to the sink, and appends the new
  // vertices' edge keys to new_vertex_edges when given.
  void add(std::int64_t brick, const Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
           Buffer<std::uint64_t>* new_vertex_edges = nullptr);

  std::uint64_t vertex_count() const { return next_id_; }
  std::uint64_t triangle_count() const { return triangles_; }
  std::size_t seam_edges_held() const { return seams_.size(); }

 private:
  struct SeamVertex {
    std::uint32_t id;
    std::uint32_t sharers_left;  // bricks still to stitch that contain the edge
  };
  // How many bricks contain the lattice edge `key` (grid edges: stitcher.cpp's
  // GridEdgeSharers, by rows).
  std::uint32_t lattice_sharers(std::uint64_t key) const;

  BrickGrid grid_;
  MeshSink& sink_;
  bool face_groups_;
  TopologyTally* topology_;
  std::unordered_map<std::uint64_t, SeamVertex> seams_;
  std::uint64_t next_id_ = 0;
  std::uint64_t triangles_ = 0;
  BrickOrder order_;
  const tet::TetLattice* lattice_;
  std::uint64_t last_code_ = 0;  // position in the order of the last brick stitched
  bool stitched_any_ = false;
  // Scratch reused across bricks.
  Buffer<std::uint32_t> global_, triangles_out_;
  Buffer<float> positions_, normals_, values_;
  std::vector<std::uint32_t> opened_, closed_;
};

}  // namespace eg
