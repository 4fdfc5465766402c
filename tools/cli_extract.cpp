// `edgegroups extract`: the flags to an eg::FileExtraction, eg::extract_file, and the
// report on stdout and in --stats. Everything else happens in the library.
#include <iostream>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "io/atomic_file.h"
#include "tools/cli.h"
#include "tools/cli_byte_size.h"
#include "tools/cli_report.h"
#include "tools/cli_volume_args.h"

namespace eg::cli {
namespace {

// The library's defaults, shown by --help (one home: ExtractOptions, edgegroups.h).
const ExtractOptions kDefaults = ExtractOptions::quality(0.0);

struct ExtractArgs {
  std::string input, output, stats, values;
  std::vector<double> isos;
  std::vector<std::int64_t> box;  // X0 Y0 Z0 X1 Y1 Z1
  bool no_draco = false;
  VolumeArgs volume;  // --dims, --type, --spacing, --origin (tools/cli_volume_args.h)
  int threads = 0;
  bool normals = false;
  bool quiet = false;
  std::string table = table_name(kDefaults.table);
  bool face_groups = false;
  double displace = kDefaults.displace;
  std::string macet = macet_name(kDefaults.macet);
  double macet_max_move = kDefaults.macet_max_move;
  double macet_strength = kDefaults.macet_strength;
  bool plain = false;
  std::string cell = cell_name(kDefaults.cell);
  bool repair = kDefaults.repair;
  double repair_threshold = kDefaults.repair_threshold;
  int repair_passes = kDefaults.repair_passes;
  std::string memory_limit;  // "512M", "2G", ... (empty: none)
  std::int64_t brick = BrickOptions{}.brick;
  int draco_bits = MeshWriteOptions{}.draco_bits;
};

// The mode's options (quality, or --plain), with every flag given explicitly on top.
ExtractOptions extract_options(const ExtractArgs& a, const CLI::App& cmd) {
  const Cell cell = *parse_cell(a.cell);  // the names are checked by CLI11
  ExtractOptions o = a.plain ? ExtractOptions::plain(a.isos[0], cell) : ExtractOptions::quality(a.isos[0], cell);
  auto given = [&](const char* flag) { return cmd.count(flag) > 0; };
  if (given("--table")) o.table = *parse_table(a.table);
  if (given("--displace")) o.displace = a.displace;
  if (given("--macet")) o.macet = *parse_macet(a.macet);
  if (given("--repair")) o.repair = a.repair;  // either spelling
  o.macet_max_move = a.macet_max_move;
  o.macet_strength = a.macet_strength;
  o.repair_threshold = a.repair_threshold;
  o.repair_passes = a.repair_passes;
  o.threads = a.threads;
  o.normals = a.normals;
  o.face_groups = a.face_groups;
  if (!a.box.empty()) o.box = IndexBox{{a.box[0], a.box[1], a.box[2]}, {a.box[3], a.box[4], a.box[5]}};
  o.progress = progress_bar(progress_enabled(a.quiet), "extract");  // the whole run: read, extract, repair, write
  return o;
}

void run_extract(const ExtractArgs& a, const CLI::App& cmd) {
  if (!a.stats.empty() && a.isos.size() > 1 && a.stats.find("{iso}") == std::string::npos)
    throw Error(ErrorCode::InvalidArgument, "several isovalues need \"{iso}\" in the --stats name too, got " + a.stats);
  for (double iso : a.isos)
    if (!a.stats.empty()) { io::AtomicFile probe(isovalue_path(a.stats, iso)); }  // fail now, not after the extraction
  FileExtraction job;
  job.input = a.input;
  job.output = a.output;
  job.read = read_options(a.volume);
  job.options = extract_options(a, cmd);
  job.write.draco_bits = a.draco_bits;
  job.write.draco = !a.no_draco;
  job.out_of_core = cmd.count("--memory-limit") > 0 || cmd.count("--brick") > 0;
  job.memory_limit = a.memory_limit.empty() ? 0 : parse_byte_size(a.memory_limit);
  if (cmd.count("--brick")) job.brick = a.brick;
  job.values = a.values;
  job.isovalues = a.isos;
  const std::vector<ExtractReport> reports = extract_files(job);
  for (const ExtractReport& report : reports) {
    const double iso = report.options.isovalue;
    for (const std::string& w : report.warnings) std::cerr << "edgegroups: warning: " << w << "\n";
    if (!a.stats.empty()) write_text_file(isovalue_path(a.stats, iso), report_json(report));
    if (!a.quiet) std::cout << "wrote " << isovalue_path(a.output, iso) << ": " << extract_report_text(report);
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
      "same mesh as in core, measured as it streams).\n"
      "Outputs by extension: .ply (binary little-endian), .obj, .stl (binary), .drc (Draco,\n"
      "positions quantized to --draco-bits), .glb (binary glTF 2.0: KHR_draco_mesh_compression,\n"
      "or plain buffers with --no-draco). Positions are in world coordinates:\n"
      "origin + index * spacing. Triangles are wound so that their normals point toward\n"
      "decreasing values (-grad f); --normals uses the same convention.\n"
      "What each output carries: normals in .ply, .obj, .drc, .glb; face groups and --values in\n"
      ".ply, .drc and .glb (face groups in a .glb need --no-draco); a flag the output cannot carry is\n"
      "an error.\n"
      "Several isovalues (--iso 30 60 90) read the volume once and write one mesh each: OUT (and\n"
      "--stats) must hold {iso}, e.g. -o out_{iso}.ply.\n"
      "Default quality mode: --table dynamic --displace 0.3 --macet projection --macet-strength 0.5\n"
      "--repair (see README, 'Quality and speed'); --plain for the classic algorithm.\n"
      "--stats FILE.json: the report as JSON (triangles, vertices, quality, topology, timing, input,\n"
      "isovalue, table, cell, cut_policy, repair, edge_groups, isovalue_error; bricks out of core, box\n"
      "with --box, values with --values).\n"
      "Progress: one bar on stderr over the whole run (read, extract, repair, write); none with -q or\n"
      "when stderr is not a terminal.\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error.");
  cmd->add_option("input", args->input, "Volume file to read")->required();
  cmd->add_option("-o,--output", args->output, "Mesh file to write (.ply, .obj, .stl, .drc or .glb; {iso}: the isovalue)")
      ->required();
  cmd->add_option("--iso", args->isos,
                  "Isovalue(s): samples below it are inside (Bourke's rule); several give one mesh each")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--box", args->box,
                  "Region of interest X0 Y0 Z0 X1 Y1 Z1: the samples X0 <= x < X1 (likewise y, z), in\n"
                  "core and out of core (only the bricks meeting it are read); the mesh is that part of\n"
                  "the whole-volume mesh")
      ->expected(6);
  cmd->add_option("--values", args->values,
                  "A second volume on the same grid, sampled (trilinear) at every vertex: PLY property\n"
                  "'value', glTF attribute _VALUE, Draco attribute 'value' (a raw file takes dims and type\n"
                  "from its name, else from --dims/--type)");
  cmd->add_flag("--no-draco", args->no_draco, ".glb output with plain buffers instead of Draco compression");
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
                  "centres). --table, --macet and --repair apply to cube only (kuhn and bcc default to none)")
      ->check(CLI::IsMember({"cube", "kuhn", "bcc"}))
      ->capture_default_str();
  cmd->add_flag("--face-groups", args->face_groups,
                "Write each triangle's edge group (cube 0-7, kuhn 0-9, bcc 0-3): PLY face property\n"
                "'edge_group', Draco metadata (the mesh stays welded), one glTF primitive per group");
  cmd->add_option("--stats", args->stats, "Write the report (quality, timing, ...) as JSON to this file");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no report on stdout");
  cmd->add_option("--memory-limit", args->memory_limit,
                  "Extract out of core, brick by brick, keeping the bricks and mesh pieces in flight\n"
                  "(and, for a .vdb, the tiles it caches: half of it) under this size (e.g. 512M, 2G);\n"
                  "the mesh streams to OUT")
      ->check([](const std::string& s) { return valid_byte_size(s) ? std::string() : "expected a size like 512M or 2G"; });
  cmd->add_option("--brick", args->brick,
                  "Cells per brick edge out of core (default: the size a .vdb stored its ranges for, else 64);\n"
                  "also extracts out of core")
      ->check(CLI::Range(std::int64_t(4), std::int64_t(1024)))
      ->capture_default_str();
  cmd->add_option("--draco-bits", args->draco_bits, "Position quantization bits of .drc and Draco .glb output")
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
  cmd->callback([args, cmd] { run_extract(*args, *cmd); });
}

}  // namespace eg::cli
