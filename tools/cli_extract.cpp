// `edgegroups extract`: read a volume, run Marching Cubes, write the mesh and report.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/edge_group_stats.h"
#include "io/atomic_file.h"
#include "tools/cli.h"
#include "tools/cli_report.h"

namespace eg::cli {
namespace {

struct ExtractArgs {
  std::string input, output, stats;
  double iso = 0.0;
  std::vector<std::int64_t> dims;
  std::string type;
  std::vector<double> spacing, origin;
  int threads = 0;
  bool normals = false;
  bool quiet = false;
  std::string table = "classic";
  bool face_groups = false;
};

std::string extension_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

ReadOptions read_options(const ExtractArgs& a) {
  ReadOptions o;
  if (!a.dims.empty()) o.dims = Dims{a.dims[0], a.dims[1], a.dims[2]};
  if (!a.type.empty()) {
    o.type = parse_voxel_type(a.type);
    if (!o.type)
      throw Error(ErrorCode::InvalidArgument, "unknown voxel type '" + a.type +
                                                  "' (use uint8, int8, uint16, int16, uint32, int32, float32, float64)");
  }
  if (!a.spacing.empty()) o.spacing = Vec3{a.spacing[0], a.spacing[1], a.spacing[2]};
  if (!a.origin.empty()) o.origin = Vec3{a.origin[0], a.origin[1], a.origin[2]};
  return o;
}

// A progress line on stderr, redrawn in place.
ProgressCallback progress_bar(bool enabled) {
  if (!enabled) return {};
  return [](double f) {
    std::fprintf(stderr, "\rextracting %3d%%", int(std::lround(100 * f)));
    if (f >= 1.0) std::fprintf(stderr, "\r               \r");
    std::fflush(stderr);
    return true;
  };
}

std::string edge_group_text(const EdgeGroupHistogram& h) {
  std::string s = "edge groups (0-7), all triangles:";
  for (std::size_t n : h.all) s += " " + std::to_string(n);
  s += "\nedge groups (0-7), 1000 worst:    ";
  for (std::size_t n : h.worst) s += " " + std::to_string(n);
  return s + "\n";
}

void run_extract(const ExtractArgs& a) {
  const std::string ext = extension_of(a.output);
  if (ext != ".ply" && ext != ".obj" && ext != ".stl")
    throw Error(ErrorCode::InvalidArgument, "unknown output format '" + ext + "' for " + a.output + " (use .ply, .obj or .stl)");
  { io::AtomicFile probe(a.output); }  // fail now, not after the extraction, if OUT is unwritable
  if (!a.stats.empty()) { io::AtomicFile probe(a.stats); }

  const Volume volume = read_volume(a.input, read_options(a));
  const VolumeView view = volume.view();
  const auto range = value_range(view);
  if (!(a.iso > range[0] && a.iso <= range[1]))
    std::cerr << "edgegroups: warning: isovalue " << a.iso << " is outside the data range [" << range[0] << ", "
              << range[1] << "]: the mesh is empty\n";

  ExtractOptions options;
  options.isovalue = a.iso;
  options.threads = a.threads;
  options.normals = a.normals;
  const auto table = parse_table(a.table);
  if (!table) throw Error(ErrorCode::InvalidArgument, "unknown table '" + a.table + "' (use classic, edgegroup or dynamic)");
  options.table = *table;
  options.face_groups = true;  // for the edge-group statistics; dropped before writing unless asked for
  options.progress = progress_bar(progress_enabled(a.quiet));
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh = extract(view, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const EdgeGroupHistogram groups = edge_group_histogram(mesh);
  if (!a.face_groups) mesh.face_groups = {};
  write_mesh(a.output, mesh);
  const QualityReport report = measure_quality(mesh);
  nlohmann::json stats = quality_json(report);
  stats["timing"] = {{"seconds", seconds},
                     {"mvoxels_per_second", seconds > 0 ? double(view.voxel_count()) / seconds / 1e6 : 0.0}};
  stats["input"] = {{"path", a.input},
                    {"dims", {view.dims[0], view.dims[1], view.dims[2]}},
                    {"type", voxel_type_name(view.type)},
                    {"spacing", {view.spacing[0], view.spacing[1], view.spacing[2]}},
                    {"origin", {view.origin[0], view.origin[1], view.origin[2]}}};
  stats["isovalue"] = a.iso;
  stats["table"] = a.table;
  stats["edge_groups"] = {{"histogram", groups.all}, {"worst_1000", groups.worst}};
  if (!a.stats.empty()) write_json_file(a.stats, stats);
  if (!a.quiet) {
    std::cout << "wrote " << a.output << ": " << mesh.vertex_count() << " vertices, " << mesh.triangle_count()
              << " triangles in " << seconds << " s (" << stats["timing"]["mvoxels_per_second"].get<double>()
              << " Mvoxel/s)\n"
              << quality_text(report) << edge_group_text(groups);
  }
}

}  // namespace

void add_extract_command(CLI::App& app) {
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* cmd = app.add_subcommand("extract", "Extract an isosurface with Marching Cubes and report its quality");
  cmd->footer(
      "Inputs: raw (.raw, .raw.gz; dims and type from --dims/--type or a NAME_XxYxZ_TYPE.raw[.gz]\n"
      "file name, x fastest), NRRD (.nrrd, .nhdr) and MetaImage (.mhd, .mha).\n"
      "Outputs by extension: .ply (binary little-endian), .obj, .stl (binary). Positions are in\n"
      "world coordinates: origin + index * spacing. Triangles are wound so that their normals\n"
      "point toward decreasing values (-grad f); --normals uses the same convention.\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error.");
  cmd->add_option("input", args->input, "Volume file to read")->required();
  cmd->add_option("-o,--output", args->output, "Mesh file to write (.ply, .obj or .stl)")->required();
  cmd->add_option("--iso", args->iso, "Isovalue: samples below it are inside (Bourke's rule)")->required();
  cmd->add_option("--dims", args->dims, "Dimensions X Y Z of a raw file (overrides the file name)")->expected(3);
  cmd->add_option("--type", args->type, "Voxel type of a raw file: uint8, int8, uint16, int16, uint32, int32, float32, float64");
  cmd->add_option("--spacing", args->spacing, "Sample spacing SX SY SZ in world units (overrides the file's)")->expected(3);
  cmd->add_option("--origin", args->origin, "World position OX OY OZ of sample (0,0,0) (overrides the file's)")->expected(3);
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--normals", args->normals, "Write per-vertex normals from central-difference gradients");
  cmd->add_option("--table", args->table,
                  "How cells are triangulated: classic (Bourke's table), edgegroup (the paper's table\n"
                  "avoiding edge group 2), dynamic (per cell, the best worst radius ratio)")
      ->check(CLI::IsMember({"classic", "edgegroup", "dynamic"}))
      ->capture_default_str();
  cmd->add_flag("--face-groups", args->face_groups, "Write each triangle's edge group (0-7) as a PLY face property 'edge_group'");
  cmd->add_option("--stats", args->stats, "Write the quality report and timing as JSON to this file");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no report on stdout");
  cmd->callback([args] { run_extract(*args); });
}

}  // namespace eg::cli
