// The out-of-core pipeline (accel/pipeline.cpp) over a chosen run of bricks: what
// eg::extract_bricked runs over every active brick, and what one rank of a distributed
// extraction (mpi/) runs over its share of them.
#pragma once

#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

// The triangles one brick passed to the sink (they come brick after brick).
struct BrickTriangles {
  std::int64_t brick = 0;  // index in the whole grid
  std::uint64_t triangles = 0;
};

// A run's mesh as the repair pass needs it, for a caller that runs the pass itself
// (mpi/rank_repair.h): the cell of each triangle, and the cells holding a triangle below
// the pass's threshold (the kernels' float rating).
struct RunRepairKeys {
  // Appended before the piece reaches the sink, so that a sink may take each piece's
  // from the end and empty the buffer (mpi/rank_spool.h), as with BrickRun::vertex_edges.
  Buffer<std::uint64_t> triangle_cells;
  std::vector<std::uint64_t> bad_cells;  // in brick order, each brick's ascending
};

struct BrickRun {
  // The bricks to extract: a run of the global order (accel/brick_order.h), whose
  // vertices are welded among themselves only. Null: every active brick (from the
  // source's stored ranges, or a pass that computes them; for BCC cells, ranges grown
  // by surface_halo, engine/cut_policy.h: a caller choosing the run must include the
  // bricks active that way).
  const std::vector<std::uint32_t>* bricks = nullptr;
  // When given, receives the grid edge (engine/grid_keys.h) of every vertex passed to the
  // sink, in vertex id order.
  Buffer<std::uint64_t>* vertex_edges = nullptr;
  // When given, receives each stitched brick's triangle count, in order, before the
  // stitcher passes the brick's piece on: a sink taking the stitched pieces finds the
  // piece's brick at the end (mpi/rank_fragments.h). With the repair pass the counts
  // hold for the repaired mesh too (the pass keeps each cell's triangles, in order:
  // engine/repair.h), whose triangles come brick after brick in the run's order (with
  // the streaming pass, in slabs: accel/brick_order.h), though the sink then gets the
  // window's slabs later; not with a box's pass, which crops (Error(Unsupported)).
  std::vector<BrickTriangles>* brick_triangles = nullptr;
  // Why brick_triangles and a box's repair pass do not go together (one text for the
  // pipeline's guard and the CLI's check before any work).
  static constexpr const char* kNoPiecesFromABoxRepair =
      "the repair pass on a box delivers no per-brick pieces: use --no-repair, or --plain";
  // With the repair pass and explicit bricks: the pass is left to the caller, which gets
  // the welded mesh unrepaired, in the kernels' frame (not yet oriented: the caller
  // repairs, then applies the volume's Orientation, engine/orientation.h), and its keys here.
  RunRepairKeys* repair_keys = nullptr;
};

// The bytes of samples the repair pass keeps out of core (accel/source_field.h), under
// a memory limit (0: none) for the whole extraction.
std::size_t repair_field_bytes(std::size_t memory_limit);

// eg::extract_bricked over `run`. A run with explicit bricks takes the repair pass only
// with run.repair_keys (the pass needs every cell around the tiles it repairs, which the
// caller gathers): Error(Unsupported) otherwise.
void extract_brick_run(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                       const BrickRun& run, MeshSink& sink, BrickStats* stats = nullptr,
                       ExtractReport* report = nullptr);

}  // namespace eg
