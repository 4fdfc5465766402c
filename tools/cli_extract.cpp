// `edgegroups extract`: read a volume, run Marching Cubes, write the mesh and report.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/edge_group_stats.h"
#include "engine/edge_groups.h"
#include "engine/isovalue_error.h"
#include "engine/marching_tetrahedra.h"
#include "io/atomic_file.h"
#include "tools/cli.h"
#include "tools/cli_report.h"
#include "tools/cli_volume_args.h"

namespace eg::cli {
namespace {

struct ExtractArgs {
  std::string input, output, stats;
  double iso = 0.0;
  VolumeArgs volume;  // --dims, --type, --spacing, --origin (tools/cli_volume_args.h)
  int threads = 0;
  bool normals = false;
  bool quiet = false;
  // The quality mode's defaults; --plain turns every one of them to plain Marching Cubes
  // unless it is given explicitly (apply_mode_defaults).
  std::string table = "dynamic";
  bool face_groups = false;
  double displace = 0.3;
  std::string macet = "projection";
  double macet_max_move = 0.5;
  double macet_strength = 0.5;
  bool plain = false;
  std::string cell = "cube";  // cube, kuhn or bcc
};

// --plain: classic table, linear cut points, no displacement, no Macet, for every
// quality option the user did not set.
void apply_mode_defaults(ExtractArgs& a, const CLI::App& cmd) {
  if (a.cell != "cube" && cmd.count("--macet") == 0) a.macet = "none";  // Macet is for cubes only
  if (!a.plain) return;
  if (cmd.count("--table") == 0) a.table = "classic";
  if (cmd.count("--displace") == 0) a.displace = 0.0;
  if (cmd.count("--macet") == 0) a.macet = "none";
}

std::string extension_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// A progress line on stderr, redrawn in place, once the work has taken a second (short
// runs stay quiet).
ProgressCallback progress_bar(bool enabled) {
  if (!enabled) return {};
  const auto start = std::chrono::steady_clock::now();
  return [start, shown = false](double f) mutable {
    if (!shown && std::chrono::steady_clock::now() - start < std::chrono::seconds(1)) return true;
    shown = true;
    std::fprintf(stderr, "\rextracting %3d%%", int(std::lround(100 * f)));
    if (f >= 1.0) std::fprintf(stderr, "\r               \r");
    std::fflush(stderr);
    return true;
  };
}

std::string edge_group_text(const EdgeGroupHistogram& h, Cell cell) {
  const std::string name = cell == Cell::Cube ? std::string("edge groups (0-7)")
                                              : std::string("edge groups (") + cell_name(cell) + " 0-" +
                                                    std::to_string(h.all.size() - 1) + ")";
  std::string s = name + ", all triangles:";
  for (std::size_t n : h.all) s += " " + std::to_string(n);
  s += "\n" + name + ", 1000 worst:    ";
  for (std::size_t n : h.worst) s += " " + std::to_string(n);
  return s + "\n";
}

void run_extract(const ExtractArgs& a) {
  const std::string ext = extension_of(a.output);
  if (ext != ".ply" && ext != ".obj" && ext != ".stl")
    throw Error(ErrorCode::InvalidArgument, "unknown output format '" + ext + "' for " + a.output + " (use .ply, .obj or .stl)");
  { io::AtomicFile probe(a.output); }  // fail now, not after the extraction, if OUT is unwritable
  if (!a.stats.empty()) { io::AtomicFile probe(a.stats); }

  const Volume volume = read_volume(a.input, read_options(a.volume));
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
  options.displace = a.displace;
  options.macet = a.macet == "projection" ? Macet::Projection : Macet::None;
  options.macet_max_move = a.macet_max_move;
  options.macet_strength = a.macet_strength;
  options.cell = a.cell == "kuhn" ? Cell::Kuhn : a.cell == "bcc" ? Cell::Bcc : Cell::Cube;
  ExtractStats guard;
  options.stats = &guard;
  options.progress = progress_bar(progress_enabled(a.quiet));
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh = extract(view, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const EdgeGroupHistogram groups = edge_group_histogram(
      mesh, options.cell == Cell::Cube ? kEdgeGroupCount : lattice_group_count(options.cell));
  const IsovalueError iso_error = isovalue_error(mesh, view, a.iso);  // after the timing on purpose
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
  stats["cell"] = a.cell;
  stats["cut_policy"] = {{"displace", a.displace},
                         {"macet", a.macet},
                         {"macet_max_move", a.macet_max_move},
                         {"macet_strength", a.macet_strength},
                         {"vertices_moved", guard.vertices_moved},
                         {"moves_shortened", guard.moves_shortened},
                         {"flat_gradients", guard.flat_gradients},
                         {"max_displacement_cells", guard.max_displacement}};
  stats["edge_groups"] = {{"histogram", groups.all}, {"worst_1000", groups.worst}};
  stats["isovalue_error"] = isovalue_error_json(iso_error);
  if (!a.stats.empty()) write_json_file(a.stats, stats);
  if (!a.quiet) {
    std::cout << "wrote " << a.output << ": " << mesh.vertex_count() << " vertices, " << mesh.triangle_count()
              << " triangles in " << seconds << " s (" << stats["timing"]["mvoxels_per_second"].get<double>()
              << " Mvoxel/s)\n"
              << quality_text(report) << edge_group_text(groups, options.cell) << isovalue_error_text(iso_error);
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
      "Default quality mode: --table dynamic --displace 0.3 --macet projection --macet-strength 0.5\n"
      "(see README,\n"
      "'Quality and speed'); --plain for the classic algorithm.\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error.");
  cmd->add_option("input", args->input, "Volume file to read")->required();
  cmd->add_option("-o,--output", args->output, "Mesh file to write (.ply, .obj or .stl)")->required();
  cmd->add_option("--iso", args->iso, "Isovalue: samples below it are inside (Bourke's rule)")->required();
  add_volume_options(cmd, args->volume);
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--normals", args->normals, "Write per-vertex normals from central-difference gradients");
  cmd->add_option("--table", args->table,
                  "How cells are triangulated: classic (Bourke's table), edgegroup (the paper's table\n"
                  "avoiding edge group 2), dynamic (per cell, the best worst radius ratio)")
      ->check(CLI::IsMember({"classic", "edgegroup", "dynamic"}))
      ->capture_default_str();
  cmd->add_option("--displace", args->displace,
                  "Perlin gain G on each cut parameter, pulling cut points toward edge middles\n"
                  "(the paper's displacement; 0.3 when given without a value)")
      ->expected(0, 1)
      ->default_str("0.3")
      ->check(CLI::Range(0.0, 0.999));
  cmd->add_option("--macet", args->macet,
                  "Move vertices: none, or projection (edge midpoint projected onto the tangent plane at\n"
                  "the cut point, the paper's Section 4.2)")
      ->check(CLI::IsMember({"none", "projection"}))
      ->capture_default_str();
  cmd->add_option("--macet-max-move", args->macet_max_move,
                  "Projection guard: a move longer than this many cells is shortened to it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--macet-strength", args->macet_strength,
                  "Fraction of the projection's move that is made (1 = the paper's full projection)")
      ->check(CLI::Range(0.001, 1.0))
      ->capture_default_str();
  cmd->add_option("--cell", args->cell,
                  "Cells: cube (Marching Cubes), kuhn (Marching Tetrahedra, 6 Kuhn tetrahedra per cube)\n"
                  "or bcc (Marching Tetrahedra on the body-centred cubic lattice: grid points and cell\n"
                  "centres). --table and --macet apply to cube only (kuhn and bcc default to --macet none)")
      ->check(CLI::IsMember({"cube", "kuhn", "bcc"}))
      ->capture_default_str();
  cmd->add_flag("--face-groups", args->face_groups,
                "Write each triangle's edge group (cube 0-7, kuhn 0-9, bcc 0-3) as a PLY face property 'edge_group'");
  cmd->add_option("--stats", args->stats, "Write the quality report and timing as JSON to this file");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no report on stdout");
  cmd->add_flag("--plain", args->plain,
                "Plain Marching Cubes: makes --table classic, no --displace and --macet none the\n"
                "defaults (options given explicitly still win). Fastest; worst triangles near 0.");
  cmd->callback([args, cmd] {
    apply_mode_defaults(*args, *cmd);
    run_extract(*args);
  });
}

}  // namespace eg::cli
