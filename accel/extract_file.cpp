// eg::extract_file(s): volume files to mesh files, measured, as `edgegroups extract`
// runs it. In core: read (the volume once, and the values volume), then per isovalue
// extract, measure, write. Out of core (a .vdb input, or asked for): per isovalue the
// bricks stream through the pipeline to a file sink and are measured as they pass.
// options.progress sees the whole run as one fraction (engine/staged_progress.h).
// extract_pieces_files (accel/extract_pieces.h): the same with a directory of per-brick
// Draco fragments for neuroglancer as the output (accel/brick_fragments.h), out of core.
#include <tbb/task_arena.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include "accel/brick_fragments.h"
#include "accel/extract_checks.h"
#include "accel/extract_pieces.h"
#include "accel/pipeline.h"
#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "engine/extract_options.h"
#include "engine/mesh_report.h"
#include "engine/staged_progress.h"
#include "io/atomic_file.h"
#include "io/mesh_formats.h"
#include "io/precomputed_mesh.h"
#include "io/volume_header.h"

namespace eg {
namespace {

// Stage weights of an in-core run, from Bonsai (256^3 uint8, gzip, default quality mode,
// 2 threads): reading 0.35 s, extracting and measuring 0.55 s, writing a PLY 0.1 s.
// The shares only shape the bar; any error shows as a change of pace between stages.
constexpr double kReadWeight = 0.35, kExtractWeight = 0.55, kWriteWeight = 0.1;
// Out of core, reading and extracting interleave in the pipeline (its own stages); the
// ranges pass of a multi-isovalue run reads the volume once.
constexpr double kRangesWeight = 0.3, kBrickedWeight = 1.0;
// extract_measured: the extraction (with its repair pass) and the measurements after it.
constexpr double kCellsWeight = 0.8, kMeasureWeight = 0.2;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void warn_if_outside(ExtractReport& report, double iso, const std::array<double, 2>& range) {
  if (iso > range[0] && iso <= range[1]) return;
  std::ostringstream s;
  s << "isovalue " << iso << " is outside the data range [" << range[0] << ", " << range[1] << "]: the mesh is empty";
  report.warnings.push_back(s.str());
}

[[noreturn]] void isovalue_required() {
  throw Error(ErrorCode::InvalidArgument, "--iso is required (only an OpenVDB level set defaults to 0)");
}

void warn_if_threads_clamped(ExtractReport& report, int threads) {
  if (const auto w = threads_warning(threads)) report.warnings.push_back(*w);
}

std::string dims_text(const Dims& d) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

// What a pieces directory cannot take: fragments carry positions only, and come from
// the bricks as the pipeline stitches them (the repair pass keeps each brick's
// triangles, but a box's pass crops the mesh it repairs: BrickRun::brick_triangles).
void check_pieces(const FileExtraction& job) {
  const std::string dir = job.output + " (--pieces)";
  if (job.options.normals || job.options.face_groups || !job.values.empty())
    throw Error(ErrorCode::InvalidArgument,
                "cannot write " + dir + ": neuroglancer fragments carry positions only (no normals, face groups or values)");
  if (job.options.repair && job.options.box)
    throw Error(ErrorCode::Unsupported, "cannot write " + dir +
                                            ": " + BrickRun::kNoPiecesFromABoxRepair);
  if (job.options.cell != Cell::Cube)
    throw Error(ErrorCode::Unsupported, "cannot write " + dir + ": pieces are bricks, of cube cells only");
  io::precomputed_grid(VolumeInfo{}, 1, job.write.draco_bits);  // 10 or 16 bits
}

// One isovalue into a pieces directory: the welded (and repaired) mesh in memory with
// each brick's triangle count, its fragments encoded in parallel, the data file, then
// the manifest.
void extract_pieces(const VolumeSource& source, const ExtractOptions& options, const BrickOptions& bricks,
                    const FileExtraction& job, const std::string& dir, ExtractReport& report) {
  Mesh mesh;
  Buffer<std::uint64_t> vertex_edges;
  std::vector<BrickTriangles> per_brick;
  {
    const std::unique_ptr<MeshSink> sink = mesh_memory_sink(mesh);
    extract_brick_run(source, options, bricks, BrickRun{nullptr, &vertex_edges, &per_brick}, *sink, nullptr, &report);
  }
  const VolumeInfo& info = source.info();
  const io::PrecomputedGrid target = io::precomputed_grid(info, bricks.brick, job.write.draco_bits);
  const BrickFragments fragments = encode_brick_fragments(mesh, vertex_edges, per_brick, BrickGrid(info.dims, bricks.brick),
                                                          target, resolved_threads(options.threads), dir);
  io::AtomicFile data(io::prepare_precomputed_dir(dir));
  data.write(fragments.bytes);
  data.commit();
  io::write_precomputed_metadata(dir, target, fragments.entries, pieces_label(options.isovalue, job.input));
}

// The job's isovalues and their output paths, checked.
std::vector<std::pair<double, std::string>> outputs_of(const FileExtraction& job) {
  const std::vector<double> isos = job.isovalues.empty() ? std::vector<double>{job.options.isovalue} : job.isovalues;
  if (isos.size() > 1 && job.output.find("{iso}") == std::string::npos)
    throw Error(ErrorCode::InvalidArgument, "several isovalues need \"{iso}\" in the output name (e.g. out_{iso}.ply), got " +
                                                job.output);
  std::vector<std::pair<double, std::string>> out;
  std::map<std::string, double> seen;
  for (double iso : isos) {
    if (!std::isfinite(iso)) throw Error(ErrorCode::InvalidArgument, "the isovalue must be a finite number");
    const std::string path = isovalue_path(job.output, iso);
    if (!seen.emplace(path, iso).second)
      throw Error(ErrorCode::InvalidArgument, "isovalue " + isovalue_path("{iso}", iso) + " is given twice");
    out.emplace_back(iso, path);
  }
  return out;
}

// extract_measured, and without the measurements when !measure (the counts only).
Mesh extract_reported(const VolumeView& view, const ExtractOptions& job_options, ExtractReport& report,
                      const VolumeView* values, bool measure) {
  if (values && values->dims != view.dims)
    throw Error(ErrorCode::InvalidArgument,
                "the values volume has " + dims_text(values->dims) + " samples, the volume " + dims_text(view.dims));
  StagedProgress stages(job_options.progress, {kCellsWeight, kMeasureWeight});
  ExtractOptions options = job_options;
  options.face_groups = job_options.face_groups || measure;  // for the edge-group report; kept only when asked for
  options.progress = stages.stage(0);
  ExtractStats stats;
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh = extract(view, options, &stats);
  const double seconds = seconds_since(start);
  report = measure ? measure_extraction(mesh, view, options, stats)  // after the clock on purpose
                   : counted_report(mesh, view, options, stats);
  report.options.face_groups = job_options.face_groups;
  report.options.progress = nullptr;
  report.timing = {seconds, 0.0, 0.0};
  warn_if_threads_clamped(report, options.threads);
  warn_if_outside(report, options.isovalue, value_range(view));
  if (!job_options.face_groups) mesh.face_groups = {};
  if (values) {
    VolumeView on_grid = *values;
    on_grid.spacing = view.spacing;
    on_grid.origin = view.origin;
    on_grid.direction = view.direction;
    add_vertex_values(mesh, on_grid);
    report.values_path = "";
  }
  stages.finish(1);
  return mesh;
}

std::vector<ExtractReport> extract_in_core(const FileExtraction& job,
                                           const std::vector<std::pair<double, std::string>>& outputs) {
  if (job.level_set_isovalue) isovalue_required();  // a level set comes from a .vdb, out of core
  std::vector<double> weights{kReadWeight, job.values.empty() ? 0.0 : kReadWeight};
  for (std::size_t i = 0; i < outputs.size(); ++i) weights.insert(weights.end(), {kExtractWeight, kWriteWeight});
  StagedProgress stages(job.options.progress, weights);

  const auto read_start = std::chrono::steady_clock::now();
  ReadOptions read = job.read;
  read.progress = stages.stage(0);
  const Volume volume = read_volume(job.input, read);
  std::optional<Volume> values;
  if (!job.values.empty()) {
    read.progress = stages.stage(1);
    values = read_volume(job.values, read);
    values->spacing = volume.spacing;  // on the volume's grid
    values->origin = volume.origin;
    values->direction = volume.direction;
  }
  const double read_seconds = seconds_since(read_start);
  const std::optional<VolumeView> values_view = values ? std::optional<VolumeView>(values->view()) : std::nullopt;

  std::vector<ExtractReport> reports;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    ExtractOptions options = job.options;
    options.isovalue = outputs[i].first;
    options.progress = stages.stage(2 + 2 * i);
    ExtractReport report;
    const Mesh mesh =
        extract_reported(volume.view(), options, report, values_view ? &*values_view : nullptr, job.measure);
    const auto write_start = std::chrono::steady_clock::now();
    MeshWriteOptions write = job.write;
    write.progress = stages.stage(3 + 2 * i);
    write_mesh(outputs[i].second, mesh, write);
    stages.finish(3 + 2 * i);
    report.timing.read_seconds = read_seconds;
    report.timing.write_seconds = seconds_since(write_start);
    if (values) report.values_path = job.values;
    reports.push_back(std::move(report));
  }
  return reports;
}

// A source whose brick ranges were computed once, for the isovalues of one run that
// would otherwise each compute them with a pass over the whole volume.
class RangesComputedOnce final : public VolumeSource {
 public:
  RangesComputedOnce(const VolumeSource& source, BrickRanges ranges) : source_(source), ranges_(std::move(ranges)) {}
  const VolumeInfo& info() const override { return source_.info(); }
  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    source_.read_box(lo, hi, out);
  }
  std::optional<BrickRanges> stored_ranges(std::int64_t brick) const override {
    return brick == ranges_.brick ? std::optional<BrickRanges>(ranges_) : source_.stored_ranges(brick);
  }
  std::uint64_t file_bytes_read() const override { return source_.file_bytes_read(); }
  std::size_t cache_bytes() const override { return source_.cache_bytes(); }

 private:
  const VolumeSource& source_;
  BrickRanges ranges_;
};

std::vector<ExtractReport> extract_out_of_core(const FileExtraction& job,
                                               const std::vector<std::pair<double, std::string>>& outputs, bool pieces) {
  ReadOptions read = job.read;
  read.cache_bytes = BrickOptions::tile_cache_bytes(job.memory_limit, job.values.empty() ? 1 : 2);
  const std::unique_ptr<VolumeSource> opened = open_volume_source(job.input, read);
  if (job.level_set_isovalue && !opened->info().level_set) isovalue_required();
  const std::unique_ptr<VolumeSource> values = job.values.empty() ? nullptr : open_volume_source(job.values, read);
  BrickOptions bricks = BrickOptions::for_source(*opened, job.memory_limit, values.get());
  if (job.brick) bricks.brick = *job.brick;
  bricks.measure = job.measure;

  // Several isovalues over a source without stored ranges: one ranges pass for all (a
  // box's ranges are computed per run: they read only the box's bricks).
  const bool share_ranges = outputs.size() > 1 && !opened->stored_ranges(bricks.brick) && !job.options.box;
  std::vector<double> weights{share_ranges ? kRangesWeight : 0.0};
  weights.insert(weights.end(), outputs.size(), kBrickedWeight);
  StagedProgress stages(job.options.progress, weights);
  std::unique_ptr<VolumeSource> shared;
  if (share_ranges) {
    tbb::task_arena arena(resolved_threads(job.options.threads));
    BrickRanges ranges = arena.execute([&] { return compute_brick_ranges(*opened, bricks.brick, stages.stage(0)); });
    shared = std::make_unique<RangesComputedOnce>(*opened, std::move(ranges));
  }
  const VolumeSource& source = shared ? *shared : *opened;

  std::vector<ExtractReport> reports;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    ExtractOptions options = job.options;
    options.isovalue = job.level_set_isovalue ? 0.0 : outputs[i].first;
    options.progress = stages.stage(1 + i);
    ExtractReport report;
    const auto start = std::chrono::steady_clock::now();
    if (pieces) {
      extract_pieces(source, options, bricks, job, outputs[i].second, report);
    } else {
      const std::unique_ptr<MeshSink> sink = mesh_file_sink(outputs[i].second, job.write);
      extract_bricked(source, options, bricks, *sink, nullptr, &report);
    }
    stages.finish(1 + i);
    report.timing.seconds = seconds_since(start);
    report.bricks->memory_limit = job.memory_limit;
    warn_if_threads_clamped(report, options.threads);
    if (values) report.values_path = job.values;
    if (report.quality.triangles == 0) {
      // An empty mesh: say whether the isovalue missed the data (the ranges are known).
      const std::optional<BrickRanges> ranges = source.stored_ranges(bricks.brick);
      if (ranges && !ranges->min.empty()) {
        std::array<double, 2> range{INFINITY, -INFINITY};
        for (std::size_t b = 0; b < ranges->min.size(); ++b)
          if (ranges->min[b] == ranges->min[b])
            range = {std::min(range[0], ranges->min[b]), std::max(range[1], ranges->max[b])};
        warn_if_outside(report, options.isovalue, range);
      }
    }
    reports.push_back(std::move(report));
  }
  return reports;
}

}  // namespace

void check_output_carries(const FileExtraction& job) {
  const MeshFormatInfo format = mesh_format_carries(job.output, job.write);
  auto refuse = [&](const char* what, bool MeshFormatInfo::*field) {
    std::string can;
    for (const char* ext : {".ply", ".obj", ".stl", ".drc", ".glb"}) {
      MeshWriteOptions plain = job.write;
      plain.draco = false;
      const std::string name = std::string("x") + ext;
      if (mesh_format_carries(name, job.write).*field)
        can += std::string(can.empty() ? "" : ", ") + ext;
      else if (mesh_format_carries(name, plain).*field)
        can += std::string(can.empty() ? "" : ", ") + ext + " without Draco";
    }
    throw Error(ErrorCode::InvalidArgument, "cannot write " + job.output + ": " + format.name + " cannot carry " + what +
                                                " (write " + can + ")");
  };
  if (job.options.normals && !format.normals) refuse("normals", &MeshFormatInfo::normals);
  if (job.options.face_groups && !format.face_groups) refuse("face groups", &MeshFormatInfo::face_groups);
  if (!job.values.empty() && !format.values) refuse("per-vertex values", &MeshFormatInfo::values);
}

std::string isovalue_path(const std::string& pattern, double iso) {
  char text[64];
  const auto end = std::to_chars(text, text + sizeof text, iso).ptr;  // shortest round trip
  const std::string value(text, end);
  std::string out;
  for (std::size_t at = 0;;) {
    const std::size_t next = pattern.find("{iso}", at);
    out += pattern.substr(at, next - at);
    if (next == std::string::npos) return out;
    out += value;
    at = next + 5;
  }
}

Mesh extract_measured(const VolumeView& view, const ExtractOptions& options, ExtractReport& report,
                      const VolumeView* values) {
  return extract_reported(view, options, report, values, true);
}

namespace {

std::vector<ExtractReport> run_files(const FileExtraction& job, bool pieces) {
  const std::vector<std::pair<double, std::string>> outputs = outputs_of(job);
  if (pieces) {
    check_pieces(job);
    for (const auto& output : outputs) io::prepare_precomputed_dir(output.second);  // fail now, not after the extraction
  } else {
    io::mesh_format_of(job.output);  // an unknown format fails now, not after the extraction
    check_output_carries(job);
    for (const auto& output : outputs) io::AtomicFile probe(output.second);  // so does an unwritable output
  }
  std::vector<ExtractReport> reports = pieces || job.out_of_core || io::ends_with_nocase(job.input, ".vdb")
                                           ? extract_out_of_core(job, outputs, pieces)
                                           : extract_in_core(job, outputs);
  for (ExtractReport& report : reports) report.input_path = job.input;
  return reports;
}

}  // namespace

std::vector<ExtractReport> extract_files(const FileExtraction& job) { return run_files(job, false); }

std::vector<ExtractReport> extract_pieces_files(const FileExtraction& job) { return run_files(job, true); }

ExtractReport extract_file(const FileExtraction& job) {
  if (job.isovalues.size() > 1)
    throw Error(ErrorCode::InvalidArgument, "extract_file takes one isovalue; extract_files takes several");
  return extract_files(job).front();
}

}  // namespace eg
