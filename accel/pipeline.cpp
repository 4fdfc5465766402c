// eg::extract_bricked: the out-of-core path, as a oneTBB flow graph
//
//   active bricks ─► limiter ─► read + extract (parallel) ─► sequencer ─► stitch + sink (serial)
//        ▲                                                                      │
//        └──────────────────────── one brick done ◄─────────────────────────────┘
//
// The limiter keeps the bricks and mesh pieces in flight under the memory limit; the
// sequencer restores the global brick order (accel/brick_order.h) so the welded output
// is the same for any thread count.
//
// A region of interest (ExtractOptions::box) takes the bricks meeting it, clipped to it.
// With the repair pass too, the welded mesh of the box and its margin is held whole,
// repaired, cropped to the box and delivered as one piece (the streaming window works
// on whole brick slabs of the grid). Per-vertex values (BrickOptions::values) are
// sampled as the pieces leave, at their final positions (accel/values_sink.h).
#include <tbb/flow_graph.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <mutex>
#include <string>

#include "accel/brick_order.h"
#include "accel/pipeline.h"
#include "accel/repair_window.h"
#include "accel/source_field.h"
#include "accel/stitcher.h"
#include "accel/values_sink.h"
#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "engine/extract_options.h"
#include "engine/isovalue_distance.h"
#include "engine/isovalue_error.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"
#include "engine/mesh_crop.h"
#include "engine/orientation.h"
#include "engine/progress.h"
#include "engine/quality_tally.h"
#include "engine/repair.h"
#include "engine/staged_progress.h"
#include "engine/tet_lattice.h"
#include "engine/topology.h"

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
  Buffer<std::uint64_t> bad_cells;       // likewise: cells holding a triangle below its threshold
  ExtractStats stats;
  TriangleMeasures measures;             // when measuring, without the repair pass
  IsovalueErrorReport isovalue_error;    // likewise
  IsovalueDistanceTally isovalue_distance;  // likewise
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

// Stage weights of a run: the pass that computes brick ranges reads the volume (or box)
// once, the bricks are read again and extracted (with the streaming repair pass), a
// box's repair pass on the whole mesh visits only bad neighbourhoods.
constexpr double kRangesWeight = 0.3, kBricksWeight = 1.0, kRepairWeight = 0.1;

class Pipeline {
 public:
  Pipeline(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks, const BrickRun& run,
           MeshSink& sink, bool measure)
      : source_(source), run_(run), info_(source.info()), options_(options), values_(bricks.values),
        box_(plan_box(options, info_.dims)),
        grid_(info_.dims, bricks.brick, box_.lo, box_.hi), plan_(plan_extraction(options)), base_(plan_.cubes),
        tets_(plan_.tets),
        measure_(measure), measure_distance_(measure && options.isovalue_distance), quality_(edge_group_count(options.cell)), sink_(sink),
        whole_repair_(options.repair && options.box.has_value()), keys_only_(options.repair && run.repair_keys) {
    if (options.repair && !keys_only_) field_ = source_sample_field(source_, repair_field_bytes(bricks.memory_limit));
    if (options.repair && !whole_repair_ && !keys_only_) {  // the pass as the bricks go (accel/repair_window.h)
      pass_ = std::make_unique<TiledRepair>(*base_.table, base_.isovalue, base_.cut, *field_, plan_.repair_params);
      const WindowMeasures measures =
          measure ? WindowMeasures{&quality_, &topology_, &isovalue_error_, measure_distance_ ? &isovalue_distance_ : nullptr}
                  : WindowMeasures{};
      window_ = std::make_unique<RepairWindow>(grid_, *pass_, *field_, base_.isovalue, sink, options.face_groups, measures);
    }
    if (whole_repair_) whole_sink_ = mesh_memory_sink(whole_);
    MeshSink& stitched = whole_repair_ ? *whole_sink_ : window_ ? static_cast<MeshSink&>(*window_) : sink;
    // Marching Tetrahedra: their vertices lie on lattice edges (engine/lattice_bricks.h).
    lattice_ = options.cell == Cell::Cube ? nullptr : &tet::lattice(options.cell);
    stitcher_ = std::make_unique<Stitcher>(grid_, stitched, options.face_groups || options.repair,
                                           measure && !options.repair ? &topology_ : nullptr, brick_order(), lattice_);
    if (run.bricks && options.repair && !keys_only_)
      throw Error(ErrorCode::Unsupported, "the repair pass needs the whole welded mesh, not a run of its bricks");
    if (keys_only_ && (options.box || options.cell != Cell::Cube || values_))
      throw Error(ErrorCode::Unsupported, "a run left to the caller's repair pass takes cube cells, no box, no values");
    // A box's pass crops the mesh it repairs, so its triangles are no longer the bricks'.
    if (run.brick_triangles && whole_repair_)
      throw Error(ErrorCode::Unsupported, BrickRun::kNoPiecesFromABoxRepair);
    base_.face_groups = options.face_groups || measure;  // the report counts edge groups
    tets_.face_groups = base_.face_groups;
    // The stencil, declared once (engine/cut_policy.h).
    halo_ = placement_halo(base_.cut, base_.normals, options.cell);
    surface_halo_ = surface_halo(options.cell);
    // The isovalue distance's walk and cubic stencil read past the cells the triangles'
    // samples lie in (engine/isovalue_distance.h), and it is measured brick by brick (with
    // the streaming repair pass too, for the slabs the pass leaves alone).
    read_halo_ = halo_ + (measure_distance_ ? kIsovalueDistanceHalo : 0);
    const std::size_t budget = brick_budget(bricks.brick, read_halo_, info_.type);
    in_flight_ = std::size_t(2 * plan_.threads + 2);
    if (bricks.memory_limit > 0) {
      if (bricks.memory_limit < budget)
        throw Error(ErrorCode::InvalidArgument, "the memory limit (" + megabytes(bricks.memory_limit) +
                                                    ") is below what one brick of " + std::to_string(bricks.brick) +
                                                    " cells needs (" + megabytes(budget) + ")");
      const std::size_t for_bricks = bricks.memory_limit - (options.repair ? repair_field_bytes(bricks.memory_limit) : 0);
      in_flight_ = std::max<std::size_t>(1, std::min(in_flight_ * 4, for_bricks / budget));
    }
  }

  int threads() const { return plan_.threads; }

  // The streaming repair pass needs whole slabs of bricks one after another.
  BrickOrder brick_order() const { return options_.repair ? BrickOrder::Slabs : BrickOrder::Morton; }

  void run(BrickStats* stats, ExtractReport* report) {
    const auto start = std::chrono::steady_clock::now();
    const std::uint64_t file_bytes_before = source_.file_bytes_read();
    std::optional<BrickRanges> ranges;
    if (!run_.bricks) ranges = source_.stored_ranges(grid_.brick());
    StagedProgress stages(options_.progress, {run_.bricks || ranges ? 0.0 : kRangesWeight, kBricksWeight,
                                              whole_repair_ ? kRepairWeight : 0.0});
    if (run_.bricks) {
      active_ = *run_.bricks;
    } else {
      if (ranges) {
        const Dims& c = ranges->counts;
        if (c != grid_.global_counts() || ranges->min.size() != std::size_t(c[0] * c[1] * c[2]) ||
            ranges->max.size() != ranges->min.size())
          throw Error(ErrorCode::InvalidInput, "the volume's stored brick ranges do not match its dimensions");
        ranges = local_ranges(*ranges);
      } else {
        ranges = compute_brick_ranges(source_, grid_, stages.stage(0));
      }
      ranges = grown_ranges(*ranges, surface_halo_);  // cells reading past their brick (BCC)
      active_ = ordered_active_bricks(grid_, *ranges, options_.isovalue, brick_order());
    }
    count_guards_ = report != nullptr;  // the guards' per-vertex counts go only to the report
    const ProgressCallback bricks_progress = stages.stage(1);
    ProgressReporter progress(bricks_progress, double(active_.size()));
    progress_ = &progress;
    run_graph();
    progress.check();
    if (error_) std::rethrow_exception(error_);
    if (whole_repair_) {
      progress.finish();
      repair_whole_mesh();
    } else if (window_) {
      window_->close();
      tally_.repair = pass_->stats();
    }
    sink_.finish();
    progress.finish();
    stages.finish(2);
    BrickStats done;
    done.bricks = std::size_t(grid_.size());
    done.active_bricks = active_.size();
    done.bytes_read = bytes_read_;
    if (window_) done.repair_window_vertices = window_->peak_vertices();
    done.file_bytes_read = source_.file_bytes_read() - file_bytes_before;
    done.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = done;
    if (report) fill(*report, done);
  }

 private:
  // The whole grid's ranges for the bricks of grid_ (a box's bricks keep their place).
  BrickRanges local_ranges(const BrickRanges& whole) const {
    BrickRanges out;
    out.brick = whole.brick;
    out.counts = grid_.counts();
    for (std::int64_t b = 0; b < grid_.size(); ++b) {
      out.min.push_back(whole.min[std::size_t(grid_.global(b))]);
      out.max.push_back(whole.max[std::size_t(grid_.global(b))]);
    }
    return out;
  }

  // A box with the repair pass: the pass on the welded mesh of the box and its margin
  // (the same result as the in-core pass on it), then the crop to the box.
  void repair_whole_mesh() {
    whole_sink_->finish();
    std::sort(bad_cells_.begin(), bad_cells_.end());
    bad_cells_.erase(std::unique(bad_cells_.begin(), bad_cells_.end()), bad_cells_.end());
    {
      const std::unique_ptr<RepairMesh> target =
          keyed_repair_mesh(whole_, vertex_edges_, triangle_cells_, *field_, base_.isovalue);
      tally_.repair = repair_mesh(*target, bad_cells_, *base_.table, base_.isovalue, base_.cut, *field_,
                                  plan_.repair_params);
    }
    if (box_.crop) crop_to_cells(whole_, vertex_edges_, triangle_cells_, info_.dims, box_.crop_lo, box_.crop_hi);
    if (measure_) {
      const std::size_t n = whole_.triangle_count();
      const std::uint8_t* groups = whole_.face_groups.empty() ? nullptr : whole_.face_groups.data();
      quality_.add(measure_triangles(whole_.positions.data(), whole_.triangles.data(), n), groups, n);
      topology_.add_mesh(whole_);
      isovalue_error_ = isovalue_error(whole_.positions.data(), whole_.triangles.data(), n, *field_, base_.isovalue);
      if (measure_distance_)
        isovalue_distance_ =
            isovalue_distance_tally(whole_.positions.data(), whole_.triangles.data(), n, *field_, base_.isovalue);
    }
    if (!options_.face_groups) whole_.face_groups = {};
    sink_.append(whole_piece(whole_));
  }

  void fill(ExtractReport& r, const BrickStats& done) const {
    r.input = info_;
    r.options = options_;
    r.options.progress = nullptr;
    r.stats = tally_;
    quality_.fill(r.quality);
    topology_.fill(r.quality);
    if (!measure_) {  // the counts the tallies would have given
      r.quality.triangles = whole_repair_ ? whole_.triangle_count() : std::size_t(stitcher_->triangle_count());
      r.quality.vertices = whole_repair_ ? whole_.vertex_count() : std::size_t(stitcher_->vertex_count());
    }
    r.edge_groups = quality_.edge_groups();
    r.isovalue_error = isovalue_error_;
    if (measure_distance_) r.isovalue_distance = isovalue_distance_.report();
    r.bricks = ExtractReport::OutOfCore{done, grid_.brick(), 0, source_.cache_bytes()};
    if (values_) {
      r.bricks->tile_cache += values_->cache_bytes();
      r.values_path = std::string();
    }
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
      const BrickBox read = grid_.with_halo(box, read_halo_);
      Buffer<unsigned char> samples;
      source_.read_box(read.lo, read.hi, samples);
      piece->bytes_read = samples.size();
      VolumeView view{samples.data(),
                      {read.hi[0] - read.lo[0] + 1, read.hi[1] - read.lo[1] + 1, read.hi[2] - read.lo[2] + 1},
                      info_.type, info_.spacing, info_.origin};
      if (lattice_) {
        extract_tetrahedra(view, box, read, *piece);
      } else {
        extract_cubes(view, box, read, *piece);
      }
      if (measure_ && !whole_repair_) {
        const Mesh& m = piece->mesh;
        // With the streaming repair pass, the window takes these for each slab the pass left
        // alone (nearly all), instead of sampling the slab again through the field.
        if (!options_.repair) piece->measures = measure_triangles(m.positions.data(), m.triangles.data(), m.triangle_count());
        const SampleBox samples{view, read.lo, info_.dims};
        piece->isovalue_error =
            isovalue_error(m.positions.data(), m.triangles.data(), m.triangle_count(), samples, base_.isovalue);
        if (measure_distance_)
          piece->isovalue_distance = isovalue_distance_tally(m.positions.data(), m.triangles.data(), m.triangle_count(),
                                                             samples, base_.isovalue);
      }
    } catch (...) {
      fail(std::current_exception());
      piece->failed = true;
    }
    return piece;
  }

  // The kernels on one brick's samples (`read`: its box with the halo), as the whole grid
  // would extract the brick's cells. Rows inside a brick nest in the pipeline's arena.
  // Either kernel's parameters for one brick: its box in the grid, its samples from
  // read.lo on, its stats and edge keys into the piece.
  template <class Params>
  Params brick_params(Params params, const BrickBox& box, const BrickBox& read, Piece& piece) const {
    params.progress = nullptr;
    params.stats = count_guards_ ? &piece.stats : nullptr;
    params.offset = read.lo;
    params.grid = info_.dims;
    params.box_lo = box.lo;
    params.box_hi = box.hi;
    params.vertex_edges = &piece.vertex_edges;
    return params;
  }

  void extract_tetrahedra(const VolumeView& view, const BrickBox& box, const BrickBox& read, Piece& piece) const {
    piece.mesh = marching_tetrahedra(view, brick_params(tets_, box, read, piece));
  }

  void extract_cubes(const VolumeView& view, const BrickBox& box, const BrickBox& read, Piece& piece) const {
    MarchingCubesParams params = brick_params(base_, box, read, piece);
    if (options_.repair) {  // the window's or the caller's pass
      params.triangle_cells = &piece.triangle_cells;
      params.bad_cells = &piece.bad_cells;
      params.bad_threshold = plan_.repair_params.threshold;
    }
    piece.mesh = marching_cubes(view, params);
  }

  void stitch_piece(Piece& piece) {
    if (piece.failed || failed_.load()) return;
    try {
      // The count first, so that a sink finds the piece's brick at the end of the list
      // when the stitcher passes the piece on (BrickRun::brick_triangles). The repair
      // pass keeps each cell's triangle count and the triangles' order (engine/repair.h),
      // so the counts hold for the repaired mesh too.
      if (run_.brick_triangles) run_.brick_triangles->push_back({grid_.global(piece.brick), piece.mesh.triangle_count()});
      if (whole_repair_) {
        stitcher_->add(piece.brick, piece.mesh, piece.vertex_edges, &vertex_edges_);
        triangle_cells_.insert(triangle_cells_.end(), piece.triangle_cells.begin(), piece.triangle_cells.end());
        bad_cells_.insert(bad_cells_.end(), piece.bad_cells.begin(), piece.bad_cells.end());
      } else if (keys_only_) {
        // The keys first, so that the sink finds the piece's triangle cells at the end of
        // the buffer when the stitcher passes the piece on (RunRepairKeys).
        RunRepairKeys& keys = *run_.repair_keys;
        keys.triangle_cells.insert(keys.triangle_cells.end(), piece.triangle_cells.begin(), piece.triangle_cells.end());
        keys.bad_cells.insert(keys.bad_cells.end(), piece.bad_cells.begin(), piece.bad_cells.end());
        stitcher_->add(piece.brick, piece.mesh, piece.vertex_edges, run_.vertex_edges);
      } else if (options_.repair) {
        window_->begin_brick(piece.brick);
        Buffer<std::uint64_t>& window_edges = window_->vertex_edges();
        const std::size_t known = window_edges.size();
        stitcher_->add(piece.brick, piece.mesh, piece.vertex_edges, &window_edges);
        // The window forgets its written vertices' edges; the caller's list keeps them all.
        if (run_.vertex_edges)
          run_.vertex_edges->insert(run_.vertex_edges->end(), window_edges.begin() + std::ptrdiff_t(known),
                                    window_edges.end());
        window_->end_brick(piece.triangle_cells, piece.bad_cells, piece.isovalue_error, piece.isovalue_distance);
      } else {
        stitcher_->add(piece.brick, piece.mesh, piece.vertex_edges, run_.vertex_edges);
      }
      bytes_read_ += piece.bytes_read;
      tally_.merge_guards(piece.stats);
      if (measure_ && !options_.repair) {
        const Mesh& m = piece.mesh;
        quality_.add(piece.measures, m.face_groups.empty() ? nullptr : m.face_groups.data(), m.triangle_count());
        merge_isovalue_error(isovalue_error_, piece.isovalue_error);
        isovalue_distance_.join(piece.isovalue_distance);
      }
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
  const BrickRun run_;
  const VolumeInfo info_;
  const ExtractOptions& options_;
  const VolumeSource* values_;  // sampled at every vertex (by the values sink), or null
  const BoxPlan box_;  // the region of interest (the whole grid without one)
  const BrickGrid grid_;
  const ExtractionPlan plan_;
  MarchingCubesParams base_;
  MarchingTetrahedraParams tets_;       // with Kuhn or BCC cells
  const tet::TetLattice* lattice_ = nullptr;  // likewise
  const bool measure_;  // fill the report's quality, topology, edge groups and isovalue error
  bool count_guards_ = true;  // the kernels' guard statistics (ExtractStats), for the report
  const bool measure_distance_;  // and its isovalue distance
  QualityTally quality_;
  TopologyTally topology_;
  IsovalueErrorReport isovalue_error_;
  IsovalueDistanceTally isovalue_distance_;
  // The repair pass, with the repair only.
  std::unique_ptr<SampleField> field_;
  std::unique_ptr<TiledRepair> pass_;
  std::unique_ptr<RepairWindow> window_;
  std::unique_ptr<Stitcher> stitcher_;
  MeshSink& sink_;
  // A box with the repair pass: the welded mesh held whole, with its keys and bad cells.
  const bool whole_repair_;
  // A run whose pass is the caller's (BrickRun::repair_keys): stitched as it comes, keyed.
  const bool keys_only_;
  Mesh whole_;
  std::unique_ptr<MeshSink> whole_sink_;
  Buffer<std::uint64_t> vertex_edges_, triangle_cells_;
  std::vector<std::uint64_t> bad_cells_;
  std::int64_t halo_ = 0, surface_halo_ = 0;
  std::int64_t read_halo_ = 0;  // halo_, plus the isovalue distance's reach when measuring here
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

// A quarter of the memory limit, 256 MiB without one. The pass moves with the bricks, so
// a bounded cache serves it (unbounded, it kept every tile it touched: 1.2 GB on 1024^3).
std::size_t repair_field_bytes(std::size_t memory_limit) {
  return memory_limit > 0 ? memory_limit / 4 : std::size_t(256) << 20;
}

void extract_brick_run(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                       const BrickRun& run, MeshSink& sink, BrickStats* stats, ExtractReport* report) {
  // orientation: the pieces go to world space, outward for a level set (engine/orientation.h)
  const VolumeInfo& info = source.info();
  // (A run left to the caller's repair pass stays in the kernels' frame, where the pass works.)
  const bool caller_repairs = options.repair && run.repair_keys;
  const auto oriented = oriented_sink(sink, caller_repairs ? Orientation({0, 0, 0}, kIdentity, false)
                                                           : Orientation(info.origin, info.direction, info.level_set));
  // values at the final positions, in the kernels' frame: before the orientation
  const std::unique_ptr<MeshSink> valued =
      bricks.values ? values_sink(*oriented, *bricks.values, info, BrickGrid(info.dims, bricks.brick)) : nullptr;
  Pipeline pipeline(source, options, bricks, run, valued ? *valued : *oriented, report != nullptr && bricks.measure);
  tbb::task_arena arena(pipeline.threads());
  arena.execute([&] { pipeline.run(stats, report); });
}

void extract_bricked(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                     MeshSink& sink, BrickStats* stats, ExtractReport* report) {
  extract_brick_run(source, options, bricks, BrickRun{}, sink, stats, report);
}

Mesh extract_bricked(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                     BrickStats* stats, ExtractReport* report) {
  Mesh mesh;
  const std::unique_ptr<MeshSink> sink = mesh_memory_sink(mesh);
  extract_bricked(source, options, bricks, *sink, stats, report);
  return mesh;
}

}  // namespace eg
