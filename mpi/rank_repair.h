// The default mode's repair pass (engine/repair.h) across the ranks of a distributed
// extraction, with the single-process result bit for bit, without holding a rank's mesh.
//
// The pass is a serial sweep over repair tiles in level order (x + 2y + 4z), and a
// tile's work reads and changes the cells within kRepairMargin of it, so it depends on
// its neighbours of lower level and, through them, on tiles arbitrarily far away: no
// fixed read-only margin makes a rank's part of it exact. But any order that runs every
// tile after its lower-level neighbours gives the same result, and cutting the tiles in
// their raster order (x fastest) into runs is such an order when the runs go one after
// another (a neighbour later in the raster order always has a higher level). So:
//
//   rank r runs the tiles [first[r], first[r + 1]) of the raster order (first[r]: the
//   tile of its first brick's first cell), from the kernels' bad cells in them (its own
//   bricks', and those other ranks' bricks have there, sent to it first: a sparse
//   exchange), after
//   ─► the state of the pass from rank r - 1 (a chain, point to point): the cells
//   waiting for later tiles, every vertex moved so far (by grid edge: first and current
//   position and normal), the triangles of the cells around them (by cube edges), the
//   cells visited; rank r applies it, runs its tiles, adds its own and sends it on
//   ─► the last rank's state, the whole pass's changes, goes back down the chain; each
//   rank applies it to its part of the output (mpi/rank_spool.h patches the spooled
//   records; a mesh held whole is changed in place).
//
// Within its run a rank works in steps, which are runs of the same order too: from the
// next tile with a bad or waiting cell, a few tiles of its tile row (kStepTiles). A step
// extracts again the cells within kRepairMargin of its tiles (every rank's active
// bricks there, in bricks of a finer grid, repair_step_brick), applies the state, runs
// its tiles and records the state, then drops that mesh. Tiles without work are
// skipped, so a rank holds the state and one step's mesh, never its own mesh, and does
// nothing beyond the exchange where the kernels left no bad triangle. The fold-overs
// left are counted in the rank's own visited cells, on their bricks extracted again
// with the final state applied.
//
// The state is sparse (what the pass changed, a few vertices on most volumes), never
// the mesh. A failure on any rank still completes the chain (the state says so), and is
// agreed on afterwards (mpi/agreement.h).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <vector>

#include "accel/pipeline.h"
#include "edgegroups/edgegroups.h"
#include "engine/orientation.h"
#include "mpi/partition.h"
#include "mpi/rank_spool.h"
#include "mpi/repair_state.h"

namespace eg::mpi {

// The tile run of every rank: rank r runs tiles [first[r], first[r + 1]) (ranks + 1 entries).
std::vector<std::uint64_t> repair_tile_runs(const BrickPartition& partition);

// Tiles a step of the pass runs past the last tile with known work (consecutive, in one
// tile row): a step starts at the next tile with a bad or waiting cell and grows while
// another follows within this many tiles.
inline constexpr std::uint64_t kStepTiles = 4;

// The cells per brick of the grid the steps extract in: the smallest divisor of the job's
// brick from 8 to kRepairTile (the brick itself when there is none), so that each lies
// inside one brick of the job's grid and a step extracts little beyond its tiles' reach.
std::int64_t repair_step_brick(std::int64_t brick);

// The cells of other ranks' active bricks within kRepairMargin cells of a rank's tiles,
// as bricks of a finer grid where the job's brick size allows (a divisor of it from 8 to
// kRepairTile cells: repair_halo_brick), each inside one brick of the job's grid: how
// much of other ranks' bricks a rank's tiles reach (what a pass holding the rank's mesh
// would extract again; the steps instead extract what their own tiles reach).
struct RepairHalo {
  std::int64_t brick = 0;             // cells per brick of the halo's grid
  std::vector<std::uint32_t> bricks;  // indices in that grid, ascending
};
std::int64_t repair_halo_brick(std::int64_t brick);
RepairHalo repair_halo(const BrickPartition& partition, const std::vector<std::uint64_t>& runs, int rank);

// A rank's welded mesh of its own bricks held whole, as extract_brick_run gives it with
// BrickRun::repair_keys (kernels' frame).
struct RankMesh {
  Mesh& mesh;
  Buffer<std::uint64_t>& vertex_edges;
  RunRepairKeys& keys;
};

struct RankRepairReport {
  ExtractStats::Repair stats;  // the whole job's, the same on every rank
  // Bricks (of repair_step_brick's grid) extracted again for the steps and the fold-over
  // count, what they read, and the most mesh one step held (bytes, with its keys).
  double halo_bricks = 0, halo_bytes_read = 0, halo_file_bytes_read = 0, step_held_bytes = 0;
  double steps = 0;
  double bytes_sent = 0, bytes_received = 0;  // the chain's messages and the bad-cell exchange
  double seconds = 0;                         // on this rank, steps included
  PassState changes;  // the whole pass's changes (the last rank's state), the same on every rank
};

// Collective over comm: the pass over the job's mesh, as the single-process out-of-core
// extraction with the same options runs it, from the kernels' bad cells of this rank's
// bricks (RunRepairKeys::bad_cells). Holds no rank's mesh; the caller applies
// report.changes to its output. Throws the agreed eg::Error on every rank when any rank
// fails.
RankRepairReport repair_chain(MPI_Comm comm, const BrickPartition& partition, const VolumeSource& source,
                              const ExtractOptions& options, const BrickOptions& bricks,
                              const std::vector<std::uint64_t>& bad_cells);

// The same, then the changes applied to a rank's mesh held whole (repaired in place).
RankRepairReport repair_across_ranks(MPI_Comm comm, const BrickPartition& partition, const VolumeSource& source,
                                     const ExtractOptions& options, const BrickOptions& bricks, RankMesh own);

// The changes as patches of a rank's spooled records (mpi/rank_spool.h), in the file's
// frame: positions and normals moved by `orientation`, triangles wound as it winds them.
SpoolPatch spool_patch(const PassState& changes, const Dims& grid, const Orientation& orientation);

}  // namespace eg::mpi
