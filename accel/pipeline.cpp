// eg::extract_bricked: the out-of-core path, as a oneTBB flow graph
//
//   active bricks ─► limiter ─► read + extract (parallel) ─► sequencer ─► stitch + sink (serial)
//        ▲                                                                      │
//        └──────────────────────── one brick done ◄─────────────────────────────┘
//
// The limiter keeps the bricks and mesh pieces in flight under the memory limit; the
// sequencer restores brick order so the welded output is the same for any thread count.
#include <tbb/flow_graph.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <string>

#include "accel/brick_grid.h"
#include "accel/brick_ranges.h"
#include "accel/span_index.h"
#include "accel/source_field.h"
#include "accel/stitcher.h"
#include "edgegroups/edgegroups.h"
#include "engine/extract_params.h"
#include "engine/marching_cubes.h"
#include "engine/orientation.h"
#include "engine/progress.h"
#include "engine/repair.h"

namespace eg {
namespace {

struct Job {
  std::size_t sequence = 0;
  std::int64_t brick = 0;
};

// The mesh of one brick on its way to the stitcher.
struct Piece {
  std::size_t sequence = 0;
  std::int64_t brick = 0;
  Mesh mesh;
  Buffer<std::uint64_t> vertex_edges;
  Buffer<std::uint64_t> triangle_cells;  // with the repair pass only
  ExtractStats stats;
  std::size_t bytes_read = 0;
  bool failed = false;  // the brick threw: the error is kept by the pipeline
};
using PiecePtr = std::shared_ptr<Piece>;

// Bytes one brick in flight may take: its samples with the halo, and a mesh piece
// sized for a surface crossing the brick several times (about 8 B^2 triangles with
// their vertices, keys and normals), plus the kernel's per-row bookkeeping.
std::size_t brick_budget(std::int64_t brick, std::int64_t halo, VoxelType type) {
  const double side = double(brick + 1 + 2 * halo);
  const double samples = side * side * side * double(voxel_size(type));
  const double triangles = 8.0 * double(brick) * double(brick);
  const double mesh = triangles * (12.0 + 1.0) + 0.5 * triangles * (12.0 + 12.0 + 8.0);
  const double rows = side * side * 64.0;
  return std::size_t(samples + mesh + rows);
}

std::string megabytes(std::size_t bytes) { return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB"; }

class Pipeline {
 public:
  Pipeline(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks, MeshSink& sink)
      : source_(source), info_(source.info()), options_(options), grid_(info_.dims, bricks.brick),
        base_(kernel_params(options)), repair_(repair_params(options)), whole_sink_(mesh_memory_sink(whole_)),
        stitcher_(grid_, options.repair ? *whole_sink_ : sink), sink_(sink) {
    if (options.cell != Cell::Cube)
      throw Error(ErrorCode::Unsupported, "bricked extraction supports cube cells only (not Kuhn or BCC tetrahedra)");
    halo_ = (base_.normals || base_.cut.macet != Macet::None) ? 1 : 0;
    const std::size_t budget = brick_budget(bricks.brick, halo_, info_.type);
    in_flight_ = std::size_t(2 * tbb::info::default_concurrency() + 2);
    if (bricks.memory_limit > 0) {
      if (bricks.memory_limit < budget)
        throw Error(ErrorCode::InvalidArgument, "the memory limit (" + megabytes(bricks.memory_limit) +
                                                    ") is below what one brick of " + std::to_string(bricks.brick) +
                                                    " cells needs (" + megabytes(budget) + ")");
      in_flight_ = std::max<std::size_t>(1, std::min(in_flight_ * 4, bricks.memory_limit / budget));
    }
  }

  void run(BrickStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    const std::uint64_t file_bytes_before = source_.file_bytes_read();
    std::optional<BrickRanges> ranges = source_.stored_ranges(grid_.brick());
    if (!ranges) ranges = compute_brick_ranges(source_, grid_.brick());
    if (ranges->counts != grid_.counts() || ranges->min.size() != std::size_t(grid_.size()))
      throw Error(ErrorCode::InvalidInput, "the volume's stored brick ranges do not match its dimensions");
    const bool has_cells = info_.dims[0] > 1 && info_.dims[1] > 1 && info_.dims[2] > 1;
    if (has_cells) active_ = SpanIndex(value_spans(*ranges)).active(options_.isovalue);
    ProgressReporter progress(options_.progress, double(active_.size()));
    progress_ = &progress;
    run_graph();
    progress.check();
    if (error_) std::rethrow_exception(error_);
    if (options_.repair) repair_whole_mesh();
    sink_.finish();
    progress.finish();
    if (options_.stats) *options_.stats = tally_;
    if (stats) {
      stats->bricks = std::size_t(grid_.size());
      stats->active_bricks = active_.size();
      stats->bytes_read = bytes_read_;
      stats->file_bytes_read = source_.file_bytes_read() - file_bytes_before;
      stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
  }

 private:
  // The repair pass needs every triangle around a vertex, also across seams: it runs on
  // the welded mesh, which is then held whole (the pass is order-independent, so the
  // result equals extract()'s). Samples come from the source, tile by tile, only
  // around the bad triangles.
  void repair_whole_mesh() {
    whole_sink_->finish();
    const ExtractStats::Repair done = repair_mesh(whole_, vertex_edges_, triangle_cells_, *base_.table,
                                                  base_.isovalue, base_.cut, *source_sample_field(source_), repair_);
    tally_.repair = done;
    MeshPiece piece;
    piece.vertex_count = whole_.vertex_count();
    piece.positions = whole_.positions.data();
    piece.normals = whole_.normals.empty() ? nullptr : whole_.normals.data();
    piece.triangle_count = whole_.triangle_count();
    piece.triangles = whole_.triangles.data();
    piece.face_groups = whole_.face_groups.empty() ? nullptr : whole_.face_groups.data();
    sink_.append(piece);
  }

  void run_graph() {
    using namespace tbb::flow;
    graph g;
    std::size_t next = 0;
    input_node<Job> source(g, [&](tbb::flow_control& fc) -> Job {
      if (next >= active_.size() || progress_->cancelled() || failed_.load()) {
        fc.stop();
        return {};
      }
      const Job job{next, std::int64_t(active_[next])};
      ++next;
      return job;
    });
    limiter_node<Job> limiter(g, in_flight_);
    function_node<Job, PiecePtr> extract(g, unlimited, [&](const Job& job) { return extract_brick(job); });
    sequencer_node<PiecePtr> order(g, [](const PiecePtr& p) { return p->sequence; });
    function_node<PiecePtr, continue_msg> stitch(g, serial, [&](const PiecePtr& p) {
      stitch_piece(*p);
      return continue_msg();
    });
    make_edge(source, limiter);
    make_edge(limiter, extract);
    make_edge(extract, order);
    make_edge(order, stitch);
    make_edge(stitch, limiter.decrementer());
    source.activate();
    g.wait_for_all();
  }

  PiecePtr extract_brick(const Job& job) {
    auto piece = std::make_shared<Piece>();
    piece->sequence = job.sequence;
    piece->brick = job.brick;
    if (failed_.load() || progress_->cancelled()) {
      piece->failed = true;
      return piece;
    }
    try {
      const BrickBox box = grid_.box(job.brick);
      const BrickBox read = grid_.with_halo(box, halo_);
      Buffer<unsigned char> samples;
      source_.read_box(read.lo, read.hi, samples);
      piece->bytes_read = samples.size();
      VolumeView view{samples.data(),
                      {read.hi[0] - read.lo[0] + 1, read.hi[1] - read.lo[1] + 1, read.hi[2] - read.lo[2] + 1},
                      info_.type, info_.spacing, info_.origin};
      MarchingCubesParams params = base_;
      params.own_arena = false;  // bricks are the parallel work; rows inside nest in this arena
      params.progress = nullptr;
      params.stats = &piece->stats;
      params.offset = read.lo;
      params.grid = info_.dims;
      params.box_lo = box.lo;
      params.box_hi = box.hi;
      params.vertex_edges = &piece->vertex_edges;
      if (options_.repair) params.triangle_cells = &piece->triangle_cells;
      piece->mesh = marching_cubes(view, params);
    } catch (...) {
      fail(std::current_exception());
      piece->failed = true;
    }
    return piece;
  }

  void stitch_piece(Piece& piece) {
    if (piece.failed || failed_.load()) return;
    try {
      stitcher_.add(piece.brick, piece.mesh, piece.vertex_edges, options_.repair ? &vertex_edges_ : nullptr);
      if (options_.repair) triangle_cells_.insert(triangle_cells_.end(), piece.triangle_cells.begin(), piece.triangle_cells.end());
      bytes_read_ += piece.bytes_read;
      tally_.vertices_moved += piece.stats.vertices_moved;
      tally_.moves_shortened += piece.stats.moves_shortened;
      tally_.flat_gradients += piece.stats.flat_gradients;
      tally_.max_displacement = std::max(tally_.max_displacement, piece.stats.max_displacement);
    } catch (...) {
      fail(std::current_exception());
    }
    progress_->advance(1.0);
  }

  void fail(std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!error_) error_ = e;
    failed_.store(true);
  }

  const VolumeSource& source_;
  const VolumeInfo info_;
  const ExtractOptions& options_;
  const BrickGrid grid_;
  const MarchingCubesParams base_;
  const RepairParams repair_;
  Mesh whole_;  // the welded mesh, with the repair pass only
  const std::unique_ptr<MeshSink> whole_sink_;
  Buffer<std::uint64_t> vertex_edges_, triangle_cells_;  // of whole_
  Stitcher stitcher_;
  MeshSink& sink_;
  std::int64_t halo_ = 0;
  std::size_t in_flight_ = 1;
  std::vector<std::uint32_t> active_;
  ProgressReporter* progress_ = nullptr;
  ExtractStats tally_;
  std::size_t bytes_read_ = 0;
  std::atomic<bool> failed_{false};
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

}  // namespace

void extract_bricked(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                     MeshSink& sink, BrickStats* stats) {
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::task_arena arena(threads);
  // orientation: the pieces go to world space, outward for a level set (engine/orientation.h)
  const auto oriented = oriented_sink(sink, Orientation(source.info().origin, source.info().direction, source.info().level_set));
  arena.execute([&] { Pipeline(source, options, bricks, *oriented).run(stats); });
}

Mesh extract_bricked(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                     BrickStats* stats) {
  Mesh mesh;
  const std::unique_ptr<MeshSink> sink = mesh_memory_sink(mesh);
  extract_bricked(source, options, bricks, *sink, stats);
  return mesh;
}

}  // namespace eg
