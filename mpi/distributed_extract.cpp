#include "mpi/distributed_extract.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <memory>
#include <thread>

#include "accel/brick_fragments.h"
#include "accel/brick_order.h"
#include "accel/extract_checks.h"
#include "accel/pipeline.h"
#include "engine/brick_ranges.h"
#include "engine/orientation.h"
#include "io/atomic_file.h"
#include "io/mesh_formats.h"
#include "io/precomputed_mesh.h"
#include "mpi/agreement.h"
#include "mpi/mesh_output.h"
#include "mpi/partition.h"
#include "mpi/rank_fragments.h"
#include "mpi/rank_part.h"
#include "mpi/rank_repair.h"
#include "mpi/rank_spool.h"

namespace eg::mpi {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::size_t mesh_bytes(const Mesh& m) {
  return 4 * (m.positions.size() + m.normals.size() + m.triangles.size()) + m.face_groups.size();
}

// Ranks on this node (they share its cores).
int ranks_on_node(MPI_Comm comm) {
  MPI_Comm node;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int size = 1;
  MPI_Comm_size(node, &size);
  MPI_Comm_free(&node);
  return size;
}

// The brick ranges: stored with the volume, or computed with every rank taking a share
// of the brick rows, then allgathered.
BrickRanges job_ranges(MPI_Comm comm, int rank, int size, const VolumeSource& source, std::int64_t brick,
                       RankReport& me) {
  const BrickGrid grid(source.info().dims, brick);
  if (std::optional<BrickRanges> stored = source.stored_ranges(brick)) {
    if (stored->counts != grid.counts() || stored->min.size() != std::size_t(grid.size()))
      throw Error(ErrorCode::InvalidInput, "the volume's stored brick ranges do not match its dimensions");
    return *stored;
  }
  const std::int64_t rows = grid.counts()[1] * grid.counts()[2], row_bricks = grid.counts()[0];
  auto first_row = [&](int r) { return rows * r / size; };
  BrickRanges ranges;
  const std::uint64_t before = source.file_bytes_read();
  agree(comm, [&] { ranges = compute_brick_ranges(source, brick, first_row(rank), first_row(rank + 1)); });
  me.range_bytes_read = double(source.file_bytes_read() - before);
  std::vector<int> counts(static_cast<std::size_t>(size)), offsets(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) {
    counts[std::size_t(r)] = int((first_row(r + 1) - first_row(r)) * row_bricks);
    offsets[std::size_t(r)] = int(first_row(r) * row_bricks);
  }
  for (std::vector<double>* v : {&ranges.min, &ranges.max})
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, v->data(), counts.data(), offsets.data(), MPI_DOUBLE, comm);
  return ranges;
}

// The pieces directory: this rank's spooled fragments at their offsets of the data file
// (in Z-curve order), then rank 0 renames it into place and writes the manifest of every
// rank's fragments (their coordinates and sizes: the only part of them that leaves the rank).
void write_pieces(MPI_Comm comm, int rank, const DistributedJob& job, const ExtractOptions& options,
                  const io::PrecomputedGrid& target, const FragmentSpool& fragments, OutputReservation& output) {
  std::vector<io::FragmentEntry> entries;
  agree(comm, [&] { entries = write_fragments_collective(comm, output.temporary(), fragments.file(), fragments.entries()); });
  agree(comm, [&] {
    if (rank != 0) return;
    output.commit();
    io::write_precomputed_metadata(job.output, target, entries, pieces_label(options.isovalue, job.input));
  });
}

}  // namespace

DistributedReport extract_distributed(MPI_Comm comm, const DistributedJob& job) {
  const auto start = Clock::now();
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  RankReport me;
  DistributedReport report;

  // Check the job and open the volume; rank 0 reserves the output.
  ExtractOptions options = job.options;
  options.progress = nullptr;
  if (options.threads == 0)
    options.threads = std::max(1, int(std::thread::hardware_concurrency()) / ranks_on_node(comm));
  me.threads = options.threads;
  OutputReservation output;
  std::unique_ptr<VolumeSource> source;
  BrickOptions bricks;
  agree(comm, [&] {
    if (options.cell != Cell::Cube)
      throw Error(ErrorCode::Unsupported, "edgegroups-mpi supports cube cells only (not Kuhn or BCC tetrahedra)");
    if (job.pieces) {
      if (options.normals || options.face_groups)
        throw Error(ErrorCode::InvalidArgument, "cannot write " + job.output +
                                                    " (--pieces): neuroglancer fragments carry positions only");
      io::precomputed_grid(VolumeInfo{}, 1, job.write.draco_bits);  // 10 or 16 bits
    } else {
      io::mesh_format_of(job.output);
      FileExtraction carried;  // refused as `edgegroups extract` refuses it
      carried.output = job.output;
      carried.options = options;
      carried.write = job.write;
      check_output_carries(carried);
    }
    if (rank == 0) {
      output.reserve(job.pieces ? io::prepare_precomputed_dir(job.output) : job.output);
      for (const std::string& f : job.rank0_files) io::AtomicFile probe(f);
    }
    ReadOptions read = job.read;
    read.cache_bytes = BrickOptions::tile_cache_bytes(job.memory_limit);
    source = open_volume_source(job.input, read);
    bricks = BrickOptions::for_source(*source, job.memory_limit);
    if (job.brick) bricks.brick = *job.brick;
    const BrickGrid checked(source->info().dims, bricks.brick);  // a bad brick size fails here, on every rank
    (void)checked;
  });
  output.share(comm, rank);
  const io::MeshFormat format = job.pieces ? io::MeshFormat::Drc : io::mesh_format_of(job.output);
  const bool spooled = !job.pieces && is_spooled(format);  // mpi/rank_spool.h

  // The partition, the same on every rank.
  auto t = Clock::now();
  const BrickGrid grid(source->info().dims, bricks.brick);
  report.stored_ranges = source->stored_ranges(bricks.brick).has_value();
  const BrickRanges ranges = job_ranges(comm, rank, size, *source, bricks.brick, me);
  // With the repair pass the single-process file comes slab after slab (accel/repair_window.h).
  const BrickOrder order = options.repair ? BrickOrder::Slabs : BrickOrder::Morton;
  const BrickPartition partition(grid, ordered_active_bricks(grid, ranges, options.isovalue, order), size, order);
  const std::vector<std::uint32_t> mine = partition.bricks_of(rank);
  me.bricks = double(mine.size());
  me.estimated_cost = partition.cost_of(rank);
  me.ranges_seconds = seconds_since(t);

  // This rank's run, welded among itself: streamed into its spool (mpi/rank_spool.h)
  // for a PLY, OBJ or STL, encoded brick by brick into its fragment spool for --pieces
  // (mpi/rank_fragments.h), held (to gather it) otherwise.
  t = Clock::now();
  Mesh local;
  Buffer<std::uint64_t> vertex_edges;
  std::vector<BrickTriangles> per_brick;
  RunRepairKeys repair_keys;
  std::unique_ptr<RankWeld> weld;
  std::unique_ptr<RankSpool> spool;
  std::unique_ptr<FragmentSpool> fragments;
  const io::PrecomputedGrid target =
      job.pieces ? io::precomputed_grid(source->info(), grid.brick(), job.write.draco_bits) : io::PrecomputedGrid{};
  // With the repair pass the pieces come in the kernels' frame, unrepaired: spooled ones
  // (and fragments) are oriented on their way into the spool, which keeps their keys for
  // the pass's patches. Only a PLY keeps face groups; an STL spool keeps every vertex's position.
  const VolumeInfo& info = source->info();
  const Orientation orientation(info.origin, info.direction, info.level_set);
  std::unique_ptr<MeshSink> oriented;
  agree(comm, [&] {
    if (spooled) {
      weld = std::make_unique<RankWeld>(partition, rank);
      spool = std::make_unique<RankSpool>(
          output.temporary() + ".rank" + std::to_string(rank), "cannot write " + job.output, *weld, vertex_edges,
          options.repair ? &repair_keys.triangle_cells : nullptr,
          format == io::MeshFormat::Ply && (options.face_groups || !options.repair),
          format == io::MeshFormat::Stl ? SpoolVertices::All : SpoolVertices::Owned);
      if (options.repair) oriented = oriented_sink(*spool, orientation);
    } else if (job.pieces) {  // with the repair pass: recorded, encoded once repaired
      weld = std::make_unique<RankWeld>(partition, rank);
      fragments = std::make_unique<FragmentSpool>(output.temporary() + ".rank" + std::to_string(rank) + ".fragments",
                                                  job.output, grid, target, mine, *weld, vertex_edges, per_brick,
                                                  options.threads, options.repair ? &repair_keys.triangle_cells : nullptr);
      if (options.repair) oriented = oriented_sink(*fragments, orientation);
    }
    BrickStats stats;
    const std::unique_ptr<MeshSink> memory = spooled || fragments ? nullptr : mesh_memory_sink(local);
    MeshSink& sink = oriented ? *oriented
                     : spooled ? static_cast<MeshSink&>(*spool)
                     : fragments ? static_cast<MeshSink&>(*fragments)
                                 : *memory;
    extract_brick_run(*source, options, bricks,
                      BrickRun{&mine, &vertex_edges, job.pieces ? &per_brick : nullptr,
                               options.repair ? &repair_keys : nullptr},
                      sink, &stats);
    me.bytes_read = double(stats.bytes_read);
    me.file_bytes_read = double(stats.file_bytes_read);
  });
  me.extract_seconds = seconds_since(t);

  // The repair pass across the ranks (mpi/rank_repair.h), its changes patched into the
  // spool, or applied to the mesh held whole, then oriented as the single process
  // orients the repaired pieces.
  if (options.repair) {
    const RankRepairReport repaired =
        spooled || fragments ? repair_chain(comm, partition, *source, options, bricks, repair_keys.bad_cells)
            : repair_across_ranks(comm, partition, *source, options, bricks, RankMesh{local, vertex_edges, repair_keys});
    repair_keys = RunRepairKeys{};
    const auto patched = Clock::now();
    agree(comm, [&] {
      if (spooled) {
        spool->patch(spool_patch(repaired.changes, info.dims, orientation));
        return;
      }
      if (fragments) {
        fragments->encode_repaired(spool_patch(repaired.changes, info.dims, orientation));
        return;
      }
      orientation.apply(local);
      if (!options.face_groups) local.face_groups = {};
    });
    report.repair = repaired.stats;
    me.halo_bricks = repaired.halo_bricks;
    me.halo_bytes_read = repaired.halo_bytes_read;
    me.halo_file_bytes_read = repaired.halo_file_bytes_read;
    me.repair_bytes_sent = repaired.bytes_sent;
    me.repair_bytes_received = repaired.bytes_received;
    me.repair_seconds = repaired.seconds + seconds_since(patched);  // with the patches
    me.repair_steps = repaired.steps;
    me.repair_step_held_bytes = repaired.step_held_bytes;
  }
  // What the output path holds of the mesh: the pipeline's largest piece when it
  // streamed (PLY, OBJ, STL; --pieces with its fragment and kept vertices), else the
  // rank's whole mesh with its edges.
  me.held_mesh_bytes = spooled     ? double(spool->held_bytes())
                       : fragments ? double(fragments->held_bytes())
                                   : double(mesh_bytes(local) + 8 * vertex_edges.size());

  // Owners, offsets, seam ids from the neighbours.
  t = Clock::now();
  agree(comm, [&] {
    if (!weld) weld = std::make_unique<RankWeld>(partition, rank, vertex_edges);
  });
  std::uint64_t counts[2] = {weld->own_vertices(), spooled     ? spool->triangles()
                                                  : fragments ? fragments->triangles()
                                                              : local.triangle_count()};
  std::uint64_t firsts[2] = {0, 0}, totals[2] = {0, 0};
  MPI_Exscan(counts, firsts, 2, MPI_UINT64_T, MPI_SUM, comm);
  if (rank == 0) firsts[0] = firsts[1] = 0;  // MPI_Exscan leaves rank 0's undefined
  MPI_Allreduce(counts, totals, 2, MPI_UINT64_T, MPI_SUM, comm);
  if (job.pieces) {
    // Each brick's fragment is its own triangles: no seam ids to exchange.
    me.weld_seconds = seconds_since(t);
    t = Clock::now();
    write_pieces(comm, rank, job, options, target, *fragments, output);
    me.spooled_bytes = double(fragments->file().size());
    me.held_fragment_bytes = double(fragments->largest_fragment_bytes());
    me.kept_vertex_bytes = double(fragments->kept_vertex_bytes());
    me.write_seconds = seconds_since(t);
  } else if (spooled) {
    agree(comm, [&] { weld->exchange(comm, firsts[0]); });
    me.weld_seconds = seconds_since(t);
    t = Clock::now();
    agree(comm, [&] {
      if (totals[0] > std::numeric_limits<std::uint32_t>::max())
        throw Error(ErrorCode::Unsupported, "the mesh would have more than 2^32 - 1 vertices");
    });
    agree(comm, [&] { write_spooled(comm, output.temporary(), job.output, format, *spool, totals[0], totals[1]); });
    agree(comm, [&] {
      if (rank == 0) output.commit();
    });
    me.spooled_bytes = double(spool->spooled_bytes());
    me.position_cache_bytes = double(spool->position_cache_bytes());
    me.position_bytes_read = double(spool->position_bytes_read());
    me.write_seconds = seconds_since(t);
  } else {
    agree(comm, [&] { weld->exchange(comm, firsts[0]); });
    RankPart part;
    agree(comm, [&] {
      part = rank_part(local, *weld, firsts[0], firsts[1], totals[0], totals[1]);
      local = Mesh{};
      vertex_edges = {};
    });
    me.weld_seconds = seconds_since(t);

    // One file, on rank 0.
    t = Clock::now();
    std::vector<RankPart> parts = gather_parts(comm, std::move(part));
    agree(comm, [&] {
      if (rank == 0) write_gathered(parts, job.output, job.write);
    });
    me.write_seconds = seconds_since(t);
  }
  me.seam_held_bytes = double(weld->held_bytes());
  const SeamTraffic& seam = weld->traffic();
  me.vertices = double(counts[0]);
  me.triangles = double(counts[1]);
  me.neighbours = seam.neighbours;
  me.seam_pairs_sent = double(seam.pairs_sent);
  me.seam_pairs_received = double(seam.pairs_received);
  me.seam_bytes_sent = double(seam.bytes_sent);
  me.seam_bytes_received = double(seam.bytes_received);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  me.max_rss_bytes = double(usage.ru_maxrss) * 1024.0;
  me.seconds = seconds_since(start);
  report.ranks.resize(rank == 0 ? std::size_t(size) : 0);
  static_assert(sizeof(RankReport) % sizeof(double) == 0, "RankReport is gathered as doubles");
  const int fields = int(sizeof(RankReport) / sizeof(double));
  MPI_Gather(&me, fields, MPI_DOUBLE, report.ranks.data(), fields, MPI_DOUBLE, 0, comm);
  report.vertices = totals[0];
  report.triangles = totals[1];
  report.brick = bricks.brick;
  report.bricks = std::size_t(grid.size());
  report.active_bricks = partition.order().size();
  report.seconds = seconds_since(start);
  return report;
}

}  // namespace eg::mpi
