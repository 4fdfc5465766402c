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
#include "io/volume_header.h"
#include "tools/cli.h"
#include "tools/cli_byte_size.h"
#include "tools/cli_paths.h"
#include "tools/cli_report.h"
#include "tools/cli_volume_args.h"

namespace eg::cli {
namespace {

struct ExtractArgs {
  std::string input, output, stats;
  std::string iso_text;    // --iso, checked by finite_isovalue
  double iso = 0.0;
  bool iso_given = false;  // without --iso only a level set .vdb extracts (at 0)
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
  bool repair = true;  // the repair pass (engine/repair.h); cube cells only
  double repair_threshold = 0.35;
  int repair_passes = ExtractOptions{}.repair_passes;
  // Out-of-core (accel/pipeline.cpp): used for .vdb inputs, or when --memory-limit or
  // --brick is given.
  std::string memory_limit;  // "512M", "2G", ... (empty: none)
  std::int64_t brick = 64;
  bool bricked = false;
  bool brick_given = false;
  int draco_bits = 16;
};

// --plain: classic table, linear cut points, no displacement, no Macet, for every
// quality option the user did not set.
void apply_mode_defaults(ExtractArgs& a, const CLI::App& cmd) {
  if (a.cell != "cube" && cmd.count("--macet") == 0) a.macet = "none";  // Macet is for cubes only
  if (a.cell != "cube" && cmd.count("--repair") == 0) a.repair = false;  // so is the repair pass
  if (!a.plain) return;
  if (cmd.count("--repair") == 0) a.repair = false;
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

ExtractOptions extract_options(const ExtractArgs& a) {
  ExtractOptions options;
  options.isovalue = a.iso;
  options.threads = a.threads;
  options.normals = a.normals;
  const auto table = parse_table(a.table);
  if (!table) throw Error(ErrorCode::InvalidArgument, "unknown table '" + a.table + "' (use classic, edgegroup or dynamic)");
  options.table = *table;
  options.face_groups = true;  // for the edge-group statistics; dropped before writing unless asked for
  options.displace = a.displace;
  options.macet = a.macet == "projection" ? Macet::Projection : a.macet == "transform" ? Macet::Transform : Macet::None;
  options.macet_max_move = a.macet_max_move;
  options.macet_strength = a.macet_strength;
  options.cell = a.cell == "kuhn" ? Cell::Kuhn : a.cell == "bcc" ? Cell::Bcc : Cell::Cube;
  options.progress = progress_bar(progress_enabled(a.quiet), "extracting");
  options.repair = a.repair;
  options.repair_threshold = a.repair_threshold;
  options.repair_passes = a.repair_passes;
  return options;
}

nlohmann::json input_json(const std::string& path, const VolumeInfo& v) {
  return {{"path", path},
          {"dims", {v.dims[0], v.dims[1], v.dims[2]}},
          {"type", voxel_type_name(v.type)},
          {"spacing", {v.spacing[0], v.spacing[1], v.spacing[2]}},
          {"origin", {v.origin[0], v.origin[1], v.origin[2]}},
          {"direction", v.direction}};
}

nlohmann::json cut_policy_json(const ExtractArgs& a, const ExtractStats& guard) {
  return {{"displace", a.displace},
          {"macet", a.macet},
          {"macet_max_move", a.macet_max_move},
          {"macet_strength", a.macet_strength},
          {"vertices_moved", guard.vertices_moved},
          {"moves_shortened", guard.moves_shortened},
          {"flat_gradients", guard.flat_gradients},
          {"max_displacement_cells", guard.max_displacement}};
}

void warn_if_outside(double iso, const std::array<double, 2>& range) {
  if (!(iso > range[0] && iso <= range[1]))
    std::cerr << "edgegroups: warning: isovalue " << iso << " is outside the data range [" << range[0] << ", "
              << range[1] << "]: the mesh is empty\n";
}

// Passes pieces on, counting what went through.
struct CountingSink : MeshSink {
  explicit CountingSink(MeshSink& inner) : inner(inner) {}
  void append(const MeshPiece& piece) override {
    vertices += piece.vertex_count;
    triangles += piece.triangle_count;
    inner.append(piece);
  }
  void finish() override { inner.finish(); }
  MeshSink& inner;
  std::uint64_t vertices = 0, triangles = 0;
};

// Brick by brick, streaming the welded mesh to OUT (accel/pipeline.cpp). The quality
// keys of the report need the whole mesh in memory, which this path avoids: run
// `edgegroups quality OUT` for them.
void run_extract_bricked(const ExtractArgs& a, ExtractOptions options) {
  const std::size_t memory_limit = a.memory_limit.empty() ? 0 : parse_byte_size(a.memory_limit);
  ReadOptions read = read_options(a.volume);
  // Half the limit for the tiles a .vdb source caches, half for the bricks in flight.
  read.cache_bytes = memory_limit / 2;
  const std::unique_ptr<VolumeSource> source = open_volume_source(a.input, read);
  if (!a.iso_given && !source->info().level_set)
    throw Error(ErrorCode::InvalidArgument, "--iso is required (only an OpenVDB level set defaults to 0)");
  BrickOptions bricks;
  bricks.brick = a.brick;
  // Without --brick, the brick size the file's ranges were stored for (edgegroups brick).
  if (!a.brick_given)
    for (std::int64_t b : {64, 32})
      if (source->stored_ranges(b)) {
        bricks.brick = b;
        break;
      }
  const bool caches_tiles = io::ends_with_nocase(a.input, ".vdb");
  bricks.memory_limit = caches_tiles ? memory_limit - read.cache_bytes : memory_limit;
  options.face_groups = a.face_groups;  // no edge-group report out of core: write them only when asked
  ExtractStats guard;
  options.stats = &guard;
  BrickStats brick_stats;
  const auto start = std::chrono::steady_clock::now();
  {
    const std::unique_ptr<MeshSink> sink = mesh_file_sink(a.output, MeshWriteOptions{a.draco_bits});
    CountingSink counted(*sink);
    extract_bricked(*source, options, bricks, counted, &brick_stats);
    if (!a.stats.empty() || !a.quiet) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const VolumeInfo& info = source->info();
      const double voxels = double(info.dims[0]) * double(info.dims[1]) * double(info.dims[2]);
      nlohmann::json stats;
      stats["vertices"] = counted.vertices;
      stats["triangles"] = counted.triangles;
      stats["timing"] = {{"seconds", seconds}, {"mvoxels_per_second", seconds > 0 ? voxels / seconds / 1e6 : 0.0}};
      stats["input"] = input_json(a.input, info);
      stats["isovalue"] = a.iso;
      stats["table"] = a.table;
      stats["cell"] = a.cell;
      stats["cut_policy"] = cut_policy_json(a, guard);
      stats["bricks"] = {{"brick", bricks.brick},
                         {"count", brick_stats.bricks},
                         {"active", brick_stats.active_bricks},
                         {"bytes_read", brick_stats.bytes_read},
                         {"file_bytes_read", brick_stats.file_bytes_read},
                         {"memory_limit", memory_limit},
                         {"tile_cache", caches_tiles ? read.cache_bytes : 0}};
      if (!a.stats.empty()) write_json_file(a.stats, stats);
      if (!a.quiet)
        std::cout << "wrote " << a.output << ": " << counted.vertices << " vertices, " << counted.triangles
                  << " triangles in " << seconds << " s (" << stats["timing"]["mvoxels_per_second"].get<double>()
                  << " Mvoxel/s), bricks of " << bricks.brick << ": " << brick_stats.active_bricks << " of "
                  << brick_stats.bricks << " active, " << double(brick_stats.bytes_read) / 1e6 << " MB read\n"
                  << "quality: run `edgegroups quality " << a.output << "` (not measured out of core)\n";
    }
  }
}

void run_extract(const ExtractArgs& a) {
  check_distinct_files({{"the input", a.input, false}, {"-o", a.output, true}, {"--stats", a.stats, true}});
  if (!a.iso_given && extension_of(a.input) != ".vdb")
    throw Error(ErrorCode::InvalidArgument, "--iso is required (only an OpenVDB level set defaults to 0)");
  const std::string ext = extension_of(a.output);
  if (ext != ".ply" && ext != ".obj" && ext != ".stl" && ext != ".drc")
    throw Error(ErrorCode::InvalidArgument,
                "unknown output format '" + ext + "' for " + a.output + " (use .ply, .obj, .stl or .drc)");
  { io::AtomicFile probe(a.output); }  // fail now, not after the extraction, if OUT is unwritable
  if (!a.stats.empty()) { io::AtomicFile probe(a.stats); }
  ExtractOptions options = extract_options(a);
  if (a.bricked || extension_of(a.input) == ".vdb") return run_extract_bricked(a, options);

  const auto read_start = std::chrono::steady_clock::now();
  const Volume volume = read_volume(a.input, read_options(a.volume));
  const double read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - read_start).count();
  const VolumeView view = volume.view();
  warn_if_outside(a.iso, value_range(view));
  ExtractStats guard;
  options.stats = &guard;
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh = extract(view, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const EdgeGroupHistogram groups = edge_group_histogram(
      mesh, options.cell == Cell::Cube ? kEdgeGroupCount : lattice_group_count(options.cell));
  const IsovalueError iso_error = isovalue_error(mesh, view, a.iso);  // after the timing on purpose
  if (!a.face_groups) mesh.face_groups = {};
  const auto write_start = std::chrono::steady_clock::now();
  write_mesh(a.output, mesh, MeshWriteOptions{a.draco_bits});
  const double write_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count();
  const QualityReport report = measure_quality(mesh);
  nlohmann::json stats = quality_json(report);
  // seconds: the extraction alone; reading the volume and writing the mesh are apart
  // (out of core they overlap with it and count in its seconds).
  stats["timing"] = {{"seconds", seconds},
                     {"mvoxels_per_second", seconds > 0 ? double(view.voxel_count()) / seconds / 1e6 : 0.0},
                     {"read_seconds", read_seconds},
                     {"write_seconds", write_seconds}};
  stats["input"] = input_json(a.input, VolumeInfo{view.dims, view.type, view.spacing, view.origin, view.direction});
  stats["isovalue"] = a.iso;
  stats["table"] = a.table;
  stats["cell"] = a.cell;
  stats["cut_policy"] = cut_policy_json(a, guard);
  stats["repair"] = repair_json(a.repair, a.repair_threshold, guard.repair);
  stats["edge_groups"] = {{"histogram", groups.all}, {"worst_1000", groups.worst}};
  stats["isovalue_error"] = isovalue_error_json(iso_error);
  if (!a.stats.empty()) write_json_file(a.stats, stats);
  if (!a.quiet) {
    std::cout << "wrote " << a.output << ": " << mesh.vertex_count() << " vertices, " << mesh.triangle_count()
              << " triangles in " << seconds << " s (" << stats["timing"]["mvoxels_per_second"].get<double>()
              << " Mvoxel/s)\n"
              << quality_text(report) << repair_text(a.repair, guard.repair) << edge_group_text(groups, options.cell)
              << isovalue_error_text(iso_error);
  }
}

}  // namespace

void add_extract_command(CLI::App& app) {
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* cmd = app.add_subcommand("extract", "Extract an isosurface with Marching Cubes and report its quality");
  cmd->footer(
      "Inputs: raw (.raw, .raw.gz; dims and type from --dims/--type or a NAME_XxYxZ_TYPE.raw[.gz]\n"
      "file name, x fastest), NRRD (.nrrd, .nhdr), MetaImage (.mhd, .mha) and OpenVDB (.vdb, e.g.\n"
      "from `edgegroups brick`). A .vdb input, --memory-limit or --brick extracts out of core:\n"
      "only the bricks active at the isovalue are read, and the welded mesh streams to OUT (the\n"
      "same mesh as in core; its quality report then comes from `edgegroups quality OUT`).\n"
      "Outputs by extension: .ply (binary little-endian), .obj, .stl (binary), .drc (Draco,\n"
      "positions quantized to --draco-bits). Positions are in\n"
      "world coordinates: origin + index * spacing. Triangles are wound so that their normals\n"
      "point toward decreasing values (-grad f); --normals uses the same convention.\n"
      "Default quality mode: --table dynamic --displace 0.3 --macet projection --macet-strength 0.5\n"
      "--repair (see README, 'Quality and speed'); --plain for the classic algorithm.\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error.");
  cmd->add_option("input", args->input, "Volume file to read")->required();
  cmd->add_option("-o,--output", args->output, "Mesh file to write (.ply, .obj or .stl)")->required();
  cmd->add_option("--iso", args->iso_text,
                  "Isovalue: samples below it are inside (Bourke's rule); 0 by default for an OpenVDB level set");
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
                  "Move vertices: none; projection (edge midpoint projected onto the tangent plane at\n"
                  "the cut point, the paper's Section 4.2); transform (our reconstruction of the original\n"
                  "Macet edge transformations: gradient push and tangential turn of each active edge,\n"
                  "then a cut on the trilinear interpolant; engine/macet_transform.h)")
      ->check(CLI::IsMember({"none", "projection", "transform"}))
      ->capture_default_str();
  cmd->add_option("--macet-max-move", args->macet_max_move,
                  "Macet guard: a projection (or transform push) longer than this many cells is shortened to it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--macet-strength", args->macet_strength,
                  "Fraction of the projection's move that is made (1 = the paper's full projection);\n"
                  "for transform, the strength of both transformations")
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
  cmd->add_option("--memory-limit", args->memory_limit,
                  "Extract out of core, brick by brick, keeping the bricks and mesh pieces in flight\n"
                  "(and, for a .vdb, the tiles it caches: half of it) under this size (e.g. 512M, 2G);\n"
                  "the mesh streams to OUT")
      ->check([](const std::string& s) { return valid_byte_size(s) ? std::string() : "expected a size like 512M or 2G"; });
  cmd->add_option("--brick", args->brick, "Cells per brick edge when out of core (.vdb inputs, --memory-limit)")
      ->check(CLI::Range(std::int64_t(4), std::int64_t(1024)))
      ->capture_default_str();
  cmd->add_option("--draco-bits", args->draco_bits, "Position quantization bits of .drc output")
      ->check(CLI::Range(1, 30))
      ->capture_default_str();
  cmd->add_flag("--repair,!--no-repair", args->repair,
                "The repair pass (default on for cube cells): vertices near triangles with radius\n"
                "ratio below --repair-threshold move to the best of a few positions on their edge");
  cmd->add_option("--repair-threshold", args->repair_threshold, "Radius ratio below which a triangle is repaired")
      ->check(CLI::Range(0.001, 1.0))
      ->capture_default_str();
  cmd->add_option("--repair-passes", args->repair_passes, "Repair sweeps at most")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--plain", args->plain,
                "Plain Marching Cubes: makes --table classic, no --displace, --macet none and\n"
                "--no-repair the defaults (options given explicitly still win). Fastest; worst\n"
                "triangles near 0.");
  cmd->callback([args, cmd] {
    args->iso_given = cmd->count("--iso") > 0;
    if (args->iso_given) args->iso = finite_isovalue("--iso", args->iso_text);
    apply_mode_defaults(*args, *cmd);
    args->brick_given = cmd->count("--brick") > 0;
    args->bricked = cmd->count("--memory-limit") > 0 || args->brick_given;
    run_extract(*args);
  });
}

}  // namespace eg::cli
