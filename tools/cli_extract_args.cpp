#include "tools/cli_extract_args.h"

#include "tools/cli_byte_size.h"

namespace eg::cli {
namespace {

// The library's defaults, shown by --help (one home: ExtractOptions, edgegroups.h).
const ExtractOptions kDefaults = ExtractOptions::quality(0.0);

}  // namespace

ExtractArgs::ExtractArgs()
    : table(table_name(kDefaults.table)),
      displace(kDefaults.displace),
      macet(macet_name(kDefaults.macet)),
      macet_max_move(kDefaults.macet_max_move),
      macet_strength(kDefaults.macet_strength),
      macet_distance(kDefaults.macet_distance),
      cell(cell_name(kDefaults.cell)),
      repair(kDefaults.repair),
      repair_threshold(kDefaults.repair_threshold),
      repair_passes(kDefaults.repair_passes),
      brick(BrickOptions{}.brick),
      draco_bits(MeshWriteOptions{}.draco_bits) {}

void add_extract_flags(CLI::App* cmd, ExtractArgs& args) {
  cmd->add_option("input", args.input, "Volume file to read")->required();
  cmd->add_option("-o,--output", args.output,
                  "Mesh file to write (.ply, .obj, .stl, .drc or .glb; with several isovalues, {iso} in the name\n"
                  "becomes each value)")
      ->required();
  cmd->add_option("--iso", args.iso_texts,
                  "Isovalue(s): samples below it are inside (Bourke's rule); 0 by default for an OpenVDB\n"
                  "level set; several (--iso 30 60 90) give one mesh each from one read of the volume")
      ->expected(1, -1);
  add_volume_options(cmd, args.volume);
  cmd->add_option("--threads", args.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--normals", args.normals, "Write per-vertex normals from central-difference gradients");
  cmd->add_flag("--isovalue-distance", args.isovalue_distance,
                "Also measure the mesh's distance in voxels to the isosurface of the volume's Catmull-Rom "
                "interpolant (the report's isovalue_distance; several times the rest of the report's time)");
  cmd->add_option("--table", args.table,
                  "How cells are triangulated: classic (Bourke's table), edgegroup (the paper's table\n"
                  "avoiding edge group 2), dynamic (per cell, the best worst radius ratio)")
      ->check(CLI::IsMember({"classic", "edgegroup", "dynamic"}))
      ->capture_default_str();
  cmd->add_option("--displace", args.displace,
                  "Perlin gain G on each cut parameter, pulling cut points toward edge middles\n"
                  "(the paper's displacement; 0.3 when given without a value)")
      ->expected(0, 1)
      ->default_str("0.3")
      ->check(CLI::Range(0.0, 0.999));
  cmd->add_option("--macet", args.macet,
                  "Move vertices: none; projection (edge midpoint projected onto the tangent plane at\n"
                  "the cut point, the paper's Section 4.2); transform (our reconstruction of the original\n"
                  "Macet edge transformations: gradient push and tangential turn of each active edge,\n"
                  "then a cut on the trilinear interpolant; engine/macet_transform.h); warp (our\n"
                  "reconstruction of Macet as the paper describes it: grid points near the surface\n"
                  "move away from it, each once for all its edges, then each edge is cut;\n"
                  "engine/macet_warp.h; with --plain it reproduces the paper's Table 2 Macet columns)")
      ->check(CLI::IsMember({"none", "projection", "transform", "warp"}))
      ->capture_default_str();
  cmd->add_option("--macet-max-move", args.macet_max_move,
                  "Macet guard: a projection (or transform push) longer than this many cells is shortened to it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--macet-strength", args.macet_strength,
                  "Fraction of the projection's move that is made (1 = the paper's full projection);\n"
                  "for transform, the strength of both transformations; for warp, the fraction of\n"
                  "its distance deficit a grid point moves")
      ->check(CLI::Range(0.001, 1.0))
      ->capture_default_str();
  cmd->add_option("--macet-distance", args.macet_distance,
                  "Warp: grid points nearer the surface than this many cells (of the smallest spacing)\n"
                  "are moved away from it")
      ->check(CLI::Range(0.001, 1.0))
      ->capture_default_str();
  cmd->add_option("--cell", args.cell,
                  "Cells: cube (Marching Cubes), kuhn (Marching Tetrahedra, 6 Kuhn tetrahedra per cube)\n"
                  "or bcc (Marching Tetrahedra on the body-centred cubic lattice: grid points and cell\n"
                  "centres). --table, --macet and --repair apply to cube only (kuhn and bcc default to none)")
      ->check(CLI::IsMember({"cube", "kuhn", "bcc"}))
      ->capture_default_str();
  cmd->add_flag("--face-groups", args.face_groups,
                "Write each triangle's edge group (cube 0-7, kuhn 0-9, bcc 0-3): PLY face property\n"
                "'edge_group', Draco metadata (the mesh stays welded), one glTF primitive per group");
  cmd->add_option("--stats", args.stats, "Write the report (quality, timing, ...) as JSON to this file");
  cmd->add_flag("-q,--quiet", args.quiet, "No progress and no report on stdout");
  cmd->add_option("--memory-limit", args.memory_limit,
                  "Extract out of core, brick by brick, keeping the bricks and mesh pieces in flight\n"
                  "(and, for a .vdb, the tiles it caches: a quarter of it) under this size (e.g. 512M, 2G);\n"
                  "the mesh streams to OUT")
      ->check([](const std::string& s) { return valid_byte_size(s) ? std::string() : "expected a size like 512M or 2G"; });
  cmd->add_option("--brick", args.brick,
                  "Cells per brick edge out of core (default: the size a .vdb stored its ranges for, else 64);\n"
                  "also extracts out of core")
      ->check(CLI::Range(std::int64_t(4), std::int64_t(1024)))
      ->capture_default_str();
  cmd->add_option("--draco-bits", args.draco_bits, "Position quantization bits of .drc and Draco .glb output")
      ->check(CLI::Range(1, 30))
      ->capture_default_str();
  cmd->add_flag("--pieces", args.pieces,
                "OUT is a directory for neuroglancer (precomputed multi-resolution mesh, created when\n"
                "missing): one Draco fragment per brick, positions only (--draco-bits 10 or 16), out of\n"
                "core; in the default mode the fragments hold the repaired mesh (not with --box:\n"
                "use --no-repair or --plain there) (docs/neuroglancer_pieces.md)");
  cmd->add_flag("--repair,!--no-repair", args.repair,
                "The repair pass (default on for cube cells): vertices near triangles with radius\n"
                "ratio below --repair-threshold move to the best of a few positions on their edge");
  cmd->add_option("--repair-threshold", args.repair_threshold, "Radius ratio below which a triangle is repaired")
      ->check(CLI::Range(0.001, 1.0))
      ->capture_default_str();
  cmd->add_option("--repair-passes", args.repair_passes, "Repair sweeps at most")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--plain", args.plain,
                "Plain Marching Cubes: makes --table classic, no --displace, --macet none and\n"
                "--no-repair the defaults (options given explicitly still win). Fastest; worst\n"
                "triangles near 0.");
}

ExtractOptions extract_options(const ExtractArgs& a, const CLI::App& cmd) {
  const Cell cell = *parse_cell(a.cell);  // the names are checked by CLI11
  const double iso = cmd.count("--iso") ? isovalues(a).front() : 0.0;
  ExtractOptions o = a.plain ? ExtractOptions::plain(iso, cell) : ExtractOptions::quality(iso, cell);
  auto given = [&](const char* flag) { return cmd.count(flag) > 0; };
  if (given("--table")) o.table = *parse_table(a.table);
  if (given("--displace")) o.displace = a.displace;
  if (given("--macet")) o.macet = *parse_macet(a.macet);
  if (given("--repair")) o.repair = a.repair;  // either spelling
  o.macet_max_move = a.macet_max_move;
  o.macet_strength = a.macet_strength;
  o.macet_distance = a.macet_distance;
  o.repair_threshold = a.repair_threshold;
  o.repair_passes = a.repair_passes;
  o.threads = a.threads;
  o.normals = a.normals;
  o.isovalue_distance = a.isovalue_distance;
  o.face_groups = a.face_groups;
  return o;
}

std::vector<double> isovalues(const ExtractArgs& a) {
  std::vector<double> out;
  for (const std::string& text : a.iso_texts) out.push_back(finite_isovalue("--iso", text));
  return out;
}

}  // namespace eg::cli
