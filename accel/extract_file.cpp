// eg::extract_file: a volume file to a mesh file, measured, as `edgegroups extract`
// runs it. In core: read, extract, measure, write. Out of core (a .vdb input, or asked
// for): bricks stream through the pipeline to a file sink and are measured as they pass.
#include <chrono>
#include <cmath>
#include <sstream>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "io/atomic_file.h"
#include "io/mesh_formats.h"
#include "io/volume_header.h"

namespace eg {
namespace {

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

ExtractReport extract_in_core(const FileExtraction& job) {
  if (job.level_set_isovalue) isovalue_required();  // a level set comes from a .vdb, out of core
  const auto read_start = std::chrono::steady_clock::now();
  const Volume volume = read_volume(job.input, job.read);
  const double read_seconds = seconds_since(read_start);
  ExtractReport report;
  const Mesh mesh = extract_measured(volume.view(), job.options, report);
  const auto write_start = std::chrono::steady_clock::now();
  write_mesh(job.output, mesh, job.write);
  report.timing.read_seconds = read_seconds;
  report.timing.write_seconds = seconds_since(write_start);
  return report;
}

ExtractReport extract_out_of_core(const FileExtraction& job) {
  ReadOptions read = job.read;
  read.cache_bytes = BrickOptions::tile_cache_bytes(job.memory_limit);
  const std::unique_ptr<VolumeSource> source = open_volume_source(job.input, read);
  ExtractOptions options = job.options;
  if (job.level_set_isovalue) {
    if (!source->info().level_set) isovalue_required();
    options.isovalue = 0.0;
  }
  BrickOptions bricks = BrickOptions::for_source(*source, job.memory_limit);
  if (job.brick) bricks.brick = *job.brick;
  ExtractReport report;
  const auto start = std::chrono::steady_clock::now();
  {
    const std::unique_ptr<MeshSink> sink = mesh_file_sink(job.output, job.write);
    extract_bricked(*source, options, bricks, *sink, nullptr, &report);
  }
  report.timing.seconds = seconds_since(start);
  report.bricks->memory_limit = job.memory_limit;
  warn_if_threads_clamped(report, options.threads);
  if (report.quality.triangles == 0) {
    // An empty mesh: say whether the isovalue missed the data (the ranges are known).
    const std::optional<BrickRanges> ranges = source->stored_ranges(bricks.brick);
    if (ranges && !ranges->min.empty()) {
      std::array<double, 2> range{INFINITY, -INFINITY};
      for (std::size_t i = 0; i < ranges->min.size(); ++i)
        if (ranges->min[i] == ranges->min[i]) range = {std::min(range[0], ranges->min[i]), std::max(range[1], ranges->max[i])};
      warn_if_outside(report, options.isovalue, range);
    }
  }
  return report;
}

}  // namespace

Mesh extract_measured(const VolumeView& view, const ExtractOptions& job_options, ExtractReport& report) {
  ExtractOptions options = job_options;
  options.face_groups = true;  // for the edge-group report; kept only when asked for
  ExtractStats stats;
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh = extract(view, options, &stats);
  const double seconds = seconds_since(start);
  report = measure_extraction(mesh, view, options, stats);  // after the clock on purpose
  report.options.face_groups = job_options.face_groups;
  report.timing = {seconds, 0.0, 0.0};
  warn_if_threads_clamped(report, options.threads);
  warn_if_outside(report, options.isovalue, value_range(view));
  if (!job_options.face_groups) mesh.face_groups = {};
  return mesh;
}

ExtractReport extract_file(const FileExtraction& job) {
  io::mesh_format_of(job.output);  // an unknown format fails now, not after the extraction
  { io::AtomicFile probe(job.output); }  // so does an unwritable output
  ExtractReport report = job.out_of_core || io::ends_with_nocase(job.input, ".vdb") ? extract_out_of_core(job)
                                                                                     : extract_in_core(job);
  report.input_path = job.input;
  return report;
}

}  // namespace eg
