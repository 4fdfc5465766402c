// eg::mpi::extract_distributed: `edgegroups extract --memory-limit ...` over the ranks of
// an MPI communicator, giving the same file byte for byte.
//
//   every rank: open the volume, brick ranges (stored, or computed a share of rows each,
//   then allgathered), the active bricks in the global order (accel/brick_order.h) cut
//   into balanced contiguous runs (mpi/partition.h)
//   ─► each rank extracts and welds its run with the out-of-core pipeline (accel/),
//   reading only its bricks and their halos; for a PLY, OBJ or STL the pieces stream
//   into the rank's spool as they come (mpi/rank_spool.h), so the rank holds no mesh part
//   (with the repair pass unrepaired, with their keys, and only the bad cells kept)
//   ─► seam vertex ids from their owners, neighbours only (mpi/rank_weld.h, which keeps
//   only the seam vertices)
//   ─► one output file: PLY, OBJ, STL with MPI-IO, each rank copying its spool at its
//   MPI_Exscan offsets in bounded chunks; .drc and .glb gathered to rank 0
//   (mpi/mesh_output.h)
//   ─► or, with `pieces`, a neuroglancer directory (io/precomputed_mesh.h): each rank
//   encodes its own bricks' Draco fragments (no seam exchange: a fragment is one
//   brick's triangles) and writes them with MPI-IO, rank 0 the manifest
//
//   ─► with the repair pass (the default mode), the pass across the ranks: a chain in
//   rank order, each rank running its run of repair tiles in steps, on the bricks a
//   step's tiles reach extracted again, only where a bad cell is; the pass's state
//   handed on point to point (mpi/rank_repair.h); its final changes patched into each
//   rank's spool (or applied to a mesh held for a gathered format)
//
// Every mode of cube cells; --pieces without the repair pass (as the single process).
// A failure on any rank becomes the same eg::Error on every rank and leaves no output
// (mpi/agreement.h).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "mpi/rank_weld.h"

namespace eg::mpi {

struct DistributedJob {
  std::string input{}, output{};
  ReadOptions read{};
  ExtractOptions options{};  // threads 0: the cores of a node shared by its ranks
  MeshWriteOptions write{};
  std::size_t memory_limit = 0;       // per rank, as eg::BrickOptions::for_source takes it
  std::optional<std::int64_t> brick;  // cells per brick (default: for_source's choice)
  // `output` is a pieces directory, the same bytes as eg::FileExtraction::pieces writes.
  bool pieces = false;
  // Files rank 0 writes after the job (e.g. the --stats JSON): checked to be writable
  // before the work starts, as the output is.
  std::vector<std::string> rank0_files{};
};

// What one rank did (plain numbers, so that rank 0 gathers them as they are).
struct RankReport {
  double bricks = 0, estimated_cost = 0;
  double vertices = 0, triangles = 0;  // owned vertices, triangles of its bricks
  double bytes_read = 0, file_bytes_read = 0, range_bytes_read = 0;
  double neighbours = 0, seam_pairs_sent = 0, seam_pairs_received = 0, seam_bytes_sent = 0, seam_bytes_received = 0;
  // The repair pass: bricks extracted again for it (its steps' and the fold-over count's,
  // in the finer grid of repair_step_brick), the chain's and the bad-cell exchange's bytes.
  double halo_bricks = 0, halo_bytes_read = 0, halo_file_bytes_read = 0, repair_bytes_sent = 0, repair_bytes_received = 0;
  // The pass's steps on this rank (mpi/rank_repair.h) and the most mesh one held.
  double repair_steps = 0, repair_step_held_bytes = 0;
  double ranges_seconds = 0, extract_seconds = 0, repair_seconds = 0, weld_seconds = 0, write_seconds = 0, seconds = 0;
  double max_rss_bytes = 0;
  // The output path's hold on the mesh: the largest mesh piece held at once (the
  // pipeline's largest with a PLY, OBJ or STL, which stream, with its keys in the default
  // mode; the rank's whole mesh and its edges otherwise), the seam lists of its weld, the
  // bytes it spooled (PLY, OBJ, STL); for an STL the position cache's slots (at most
  // PositionCache's 6 MiB) and the bytes it read from the positions spool. With --pieces
  // the largest piece with the fragment it made and the vertices kept for later bricks.
  double held_mesh_bytes = 0, seam_held_bytes = 0, spooled_bytes = 0;
  double position_cache_bytes = 0, position_bytes_read = 0;
  // --pieces (mpi/rank_fragments.h): the largest fragment held before it went to the
  // spool (spooled_bytes: all of the rank's), and the most the spool kept of earlier
  // bricks' vertices for the later bricks of its run (held_mesh_bytes counts them too).
  double held_fragment_bytes = 0, kept_vertex_bytes = 0;
  double threads = 0;
};

struct DistributedReport {
  std::uint64_t vertices = 0, triangles = 0;
  std::int64_t brick = 0;
  std::size_t bricks = 0, active_bricks = 0;
  bool stored_ranges = false;  // the source had them (no pass to compute them)
  std::optional<ExtractStats::Repair> repair;  // with the repair pass: the job's
  double seconds = 0.0;        // wall time on rank 0, from opening the volume to the renamed file
  std::vector<RankReport> ranks{};  // on rank 0 only: one per rank
};

// Collective over comm. Throws eg::Error on every rank when any rank fails.
DistributedReport extract_distributed(MPI_Comm comm, const DistributedJob& job);

}  // namespace eg::mpi
