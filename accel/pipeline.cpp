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
#include <cmath>
#include <chrono>
#include <exception>
#include <memory>
#include <mutex>
#include <string>

#include "accel/source_field.h"
#include "accel/span_index.h"
#include "accel/stitcher.h"
#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "engine/extract_options.h"
#include "engine/isovalue_error.h"
#include "engine/marching_cubes.h"
#include "engine/mesh_crop.h"
#include "engine/region_field.h"
#include "engine/progress.h"
#include "engine/quality_tally.h"
#include "engine/repair.h"
#include "engine/staged_progress.h"
#include "engine/topology.h"
#include "engine/vertex_values.h"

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
  TriangleMeasures measures;             // when measuring, without the repair pass
  IsovalueErrorReport isovalue_error;    // likewise
  std::size_t bytes_read = 0;
  bool failed = false;  // the brick threw: the error is kept by the pipeline
};
using PiecePtr = std::shared_ptr<Piece>;

// Bytes one brick in flight may take: its samples with the halo (and those of the values
// volume, with its halo), and a mesh piece sized for a surface crossing the brick several
// times (about 8 B^2 triangles with their vertices, keys and normals), plus the kernel's
// per-row bookkeeping.
std::size_t brick_budget(std::int64_t brick, std::int64_t halo, VoxelType type, const VolumeInfo* values,
                         std::int64_t values_halo) {
  const double side = double(brick + 1 + 2 * halo);
  const double values_side = double(brick + 1 + 2 * values_halo);
  const double samples = side * side * side * double(voxel_size(type)) +
                         (values ? values_side * values_side * values_side * double(voxel_size(values->type)) : 0.0);
  const double triangles = 8.0 * double(brick) * double(brick);
  const double mesh = triangles * (12.0 + 1.0) + 0.5 * triangles * (12.0 + 12.0 + 8.0);
  const double rows = side * side * 64.0;
  return std::size_t(samples + mesh + rows);
}

std::string megabytes(std::size_t bytes) { return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB"; }

// Stage weights of a run: the pass that computes brick ranges reads the whole volume (or
// box) once, the bricks are read again and extracted, the repair pass visits only bad
// neighbourhoods.
constexpr double kRangesWeight = 0.3, kBricksWeight = 1.0, kRepairWeight = 0.1;

// Halo samples a vertex's value needs around a brick: Macet moves vertices off their
// edges by up to macet_max_move cells, into neighbouring cells.
std::int64_t values_halo(const ExtractOptions& o) {
  return o.macet == Macet::None ? 0 : std::int64_t(std::ceil(o.macet_max_move)) + 1;
}

class Pipeline {
 public:
  Pipeline(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks, MeshSink& sink,
           bool measure)
      : source_(source), info_(source.info()), options_(options), values_(bricks.values),
        box_(plan_box(options, info_.dims)), grid_(info_.dims, bricks.brick, box_.lo, box_.hi),
        plan_(plan_extraction(options)), base_(plan_.cubes), measure_(measure),
        quality_(edge_group_count(options.cell)), whole_sink_(mesh_memory_sink(whole_)),
        stitcher_(grid_, options.repair ? *whole_sink_ : sink, options.face_groups || options.repair,
                  measure && !options.repair ? &topology_ : nullptr),
        sink_(sink) {
    if (options.cell != Cell::Cube)
      throw Error(ErrorCode::Unsupported, "bricked extraction supports cube cells only (not Kuhn or BCC tetrahedra)");
    base_.face_groups = options.face_groups || measure;  // the report counts edge groups
    halo_ = (base_.normals || base_.cut.macet != Macet::None) ? 1 : 0;
    if (values_ && values_->info().dims != info_.dims)
      throw Error(ErrorCode::InvalidArgument, "the values volume has " + dims_text(values_->info().dims) +
                                                  " samples, the volume " + dims_text(info_.dims));
    values_halo_ = values_halo(options);
    const std::size_t budget =
        brick_budget(bricks.brick, halo_, info_.type, values_ ? &values_->info() : nullptr, values_halo_);
    in_flight_ = std::size_t(2 * plan_.threads + 2);
    if (bricks.memory_limit > 0) {
      if (bricks.memory_limit < budget)
        throw Error(ErrorCode::InvalidArgument, "the memory limit (" + megabytes(bricks.memory_limit) +
                                                    ") is below what one brick of " + std::to_string(bricks.brick) +
                                                    " cells needs (" + megabytes(budget) + ")");
      in_flight_ = std::max<std::size_t>(1, std::min(in_flight_ * 4, bricks.memory_limit / budget));
    }
  }

  int threads() const { return plan_.threads; }

  void run(BrickStats* stats, ExtractReport* report) {
    const auto start = std::chrono::steady_clock::now();
    const std::uint64_t file_bytes_before = source_.file_bytes_read();
    std::optional<BrickRanges> ranges = source_.stored_ranges(grid_.brick());
    StagedProgress stages(options_.progress,
                          {ranges ? 0.0 : kRangesWeight, kBricksWeight, options_.repair ? kRepairWeight : 0.0});
    if (ranges) {
      const Dims& c = ranges->counts;
      if (c != grid_.global_counts() || ranges->min.size() != std::size_t(c[0] * c[1] * c[2]) ||
          ranges->max.size() != ranges->min.size())
        throw Error(ErrorCode::InvalidInput, "the volume's stored brick ranges do not match its dimensions");
      ranges = local_ranges(*ranges);
    } else {
      ranges = compute_brick_ranges(source_, grid_, stages.stage(0));
    }
    const bool has_cells = info_.dims[0] > 1 && info_.dims[1] > 1 && info_.dims[2] > 1;
    if (has_cells) active_ = SpanIndex(value_spans(*ranges)).active(options_.isovalue);
    const ProgressCallback bricks_progress = stages.stage(1);
    ProgressReporter progress(bricks_progress, double(active_.size()));
    progress_ = &progress;
    run_graph();
    progress.check();
    if (error_) std::rethrow_exception(error_);
    progress.finish();
    if (options_.repair) repair_whole_mesh();
    sink_.finish();
    stages.finish(2);
    BrickStats done;
    done.bricks = std::size_t(grid_.size());
    done.active_bricks = active_.size();
    done.bytes_read = bytes_read_;
    done.file_bytes_read = source_.file_bytes_read() - file_bytes_before;
    done.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = done;
    if (report) fill(*report, done);
  }

 private:
  static std::string dims_text(const Dims& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
  }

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

  void fill(ExtractReport& r, const BrickStats& done) const {
    r.input = info_;
    r.options = options_;
    r.options.progress = nullptr;
    r.stats = tally_;
    quality_.fill(r.quality);
    topology_.fill(r.quality);
    r.edge_groups = quality_.edge_groups();
    r.isovalue_error = isovalue_error_;
    r.bricks = ExtractReport::OutOfCore{done, grid_.brick(), 0, source_.cache_bytes() + (values_ ? values_->cache_bytes() : 0)};
    if (values_) r.values_path = std::string();
  }

  // The repair pass needs every triangle around a vertex, also across seams: it runs on
  // the welded mesh, which is then held whole (the pass is order-independent, so the
  // result equals extract()'s). Samples come from the source, tile by tile, only
  // around the bad triangles.
  void repair_whole_mesh() {
    whole_sink_->finish();
    const std::unique_ptr<SampleField> field = source_sample_field(source_);
    if (!options_.box) {
      tally_.repair = repair_mesh(whole_, vertex_edges_, triangle_cells_, *base_.table, base_.isovalue, base_.cut,
                                  *field, plan_.repair_params);
    } else {  // on the extracted region as a grid of its own (engine/region_field.h), then cropped to the box
      const RegionField region(*field, box_.lo, box_.hi);
      region.to_region(vertex_edges_, triangle_cells_, info_.dims);
      tally_.repair = repair_mesh(whole_, vertex_edges_, triangle_cells_, *base_.table, base_.isovalue, base_.cut,
                                  region, plan_.repair_params);
      if (box_.crop)
        crop_to_cells(whole_, vertex_edges_, triangle_cells_, region.dims(), region.local(box_.crop_lo),
                      region.local(box_.crop_hi));
    }
    if (values_) {  // at the repaired positions, tile by tile around the surface
      whole_.values.resize(whole_.vertex_count());
      vertex_values(whole_.positions.data(), whole_.vertex_count(), *source_sample_field(*values_), whole_.values.data());
    }
    if (measure_) {
      const std::size_t n = whole_.triangle_count();
      const std::uint8_t* groups = whole_.face_groups.empty() ? nullptr : whole_.face_groups.data();
      quality_.add(measure_triangles(whole_.positions.data(), whole_.triangles.data(), n), groups, n);
      topology_.add_mesh(whole_);
      isovalue_error_ = isovalue_error(whole_.positions.data(), whole_.triangles.data(), n, *field, base_.isovalue);
    }
    if (!options_.face_groups) whole_.face_groups = {};
    sink_.append(whole_piece(whole_));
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
      MarchingCubesParams params = base_;  // rows inside a brick nest in the pipeline's arena
      params.progress = nullptr;
      params.stats = &piece->stats;
      params.offset = read.lo;
      params.grid = info_.dims;
      params.box_lo = box.lo;
      params.box_hi = box.hi;
      params.vertex_edges = &piece->vertex_edges;
      if (options_.repair) params.triangle_cells = &piece->triangle_cells;
      piece->mesh = marching_cubes(view, params);
      if (values_ && !options_.repair) {  // with the repair pass: once its moves are made
        const BrickBox around = grid_.with_halo(box, values_halo_);
        Buffer<unsigned char> values;
        values_->read_box(around.lo, around.hi, values);
        piece->bytes_read += values.size();
        const VolumeView values_view{values.data(),
                                     {around.hi[0] - around.lo[0] + 1, around.hi[1] - around.lo[1] + 1,
                                      around.hi[2] - around.lo[2] + 1},
                                     values_->info().type, info_.spacing, info_.origin};
        Mesh& m = piece->mesh;
        m.values.resize(m.vertex_count());
        vertex_values(m.positions.data(), m.vertex_count(), SampleBox{values_view, around.lo, info_.dims}, m.values.data());
      }
      if (measure_ && !options_.repair) {
        const Mesh& m = piece->mesh;
        piece->measures = measure_triangles(m.positions.data(), m.triangles.data(), m.triangle_count());
        piece->isovalue_error = isovalue_error(m.positions.data(), m.triangles.data(), m.triangle_count(),
                                               SampleBox{view, read.lo, info_.dims}, base_.isovalue);
      }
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
      tally_.merge_guards(piece.stats);
      if (measure_ && !options_.repair) {
        const Mesh& m = piece.mesh;
        quality_.add(piece.measures, m.face_groups.empty() ? nullptr : m.face_groups.data(), m.triangle_count());
        merge_isovalue_error(isovalue_error_, piece.isovalue_error);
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
  const VolumeInfo info_;
  const ExtractOptions& options_;
  const VolumeSource* values_;  // sampled at every vertex, or null
  const BoxPlan box_;           // the region of interest (the whole grid without one)
  const BrickGrid grid_;
  const ExtractionPlan plan_;
  MarchingCubesParams base_;
  const bool measure_;  // fill the report's quality, topology, edge groups and isovalue error
  QualityTally quality_;
  TopologyTally topology_;
  IsovalueErrorReport isovalue_error_;
  Mesh whole_;  // the welded mesh, with the repair pass only
  const std::unique_ptr<MeshSink> whole_sink_;
  Buffer<std::uint64_t> vertex_edges_, triangle_cells_;  // of whole_
  Stitcher stitcher_;
  MeshSink& sink_;
  std::int64_t halo_ = 0, values_halo_ = 0;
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
                     MeshSink& sink, BrickStats* stats, ExtractReport* report) {
  Pipeline pipeline(source, options, bricks, sink, report != nullptr);
  tbb::task_arena arena(pipeline.threads());
  arena.execute([&] { pipeline.run(stats, report); });
}

Mesh extract_bricked(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                     BrickStats* stats, ExtractReport* report) {
  Mesh mesh;
  const std::unique_ptr<MeshSink> sink = mesh_memory_sink(mesh);
  extract_bricked(source, options, bricks, *sink, stats, report);
  return mesh;
}

}  // namespace eg
