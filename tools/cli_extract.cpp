// `edgegroups extract`: the flags to an eg::FileExtraction, eg::extract_file, and the
// report on stdout and in --stats. Everything else happens in the library.
#include <iostream>
#include <string>

#include "edgegroups/edgegroups.h"
#include "io/atomic_file.h"
#include "tools/cli.h"
#include "tools/cli_byte_size.h"
#include "tools/cli_extract_args.h"
#include "tools/cli_paths.h"
#include "tools/cli_report.h"

namespace eg::cli {
namespace {

void run_extract(const ExtractArgs& a, const CLI::App& cmd) {
  check_distinct_files({{"the input", a.input, false}, {"-o", a.output, true}, {"--stats", a.stats, true}});
  if (!a.stats.empty()) { io::AtomicFile probe(a.stats); }  // fail now, not after the extraction
  FileExtraction job;
  job.input = a.input;
  job.output = a.output;
  job.read = read_options(a.volume);
  job.options = extract_options(a, cmd);
  job.level_set_isovalue = cmd.count("--iso") == 0;  // a level set's 0, else --iso is needed
  job.options.progress = progress_bar(progress_enabled(a.quiet), "extracting");
  job.write.draco_bits = a.draco_bits;
  job.out_of_core = cmd.count("--memory-limit") > 0 || cmd.count("--brick") > 0;
  job.memory_limit = a.memory_limit.empty() ? 0 : parse_byte_size(a.memory_limit);
  if (cmd.count("--brick")) job.brick = a.brick;
  const ExtractReport report = extract_file(job);
  for (const std::string& w : report.warnings) std::cerr << "edgegroups: warning: " << w << "\n";
  if (!a.stats.empty()) write_text_file(a.stats, report_json(report));
  if (!a.quiet) std::cout << "wrote " << a.output << ": " << extract_report_text(report);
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
      "positions quantized to --draco-bits). Positions are in world coordinates:\n"
      "origin + index * spacing. Triangles are wound so that their normals point toward\n"
      "decreasing values (-grad f); --normals uses the same convention.\n"
      "Default quality mode: --table dynamic --displace 0.3 --macet projection --macet-strength 0.5\n"
      "--repair (see README, 'Quality and speed'); --plain for the classic algorithm.\n"
      "--stats FILE.json: the report as JSON (triangles, vertices, quality, topology, timing, input,\n"
      "isovalue, table, cell, cut_policy, repair, edge_groups, isovalue_error; bricks out of core).\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error.");
  add_extract_flags(cmd, *args);
  cmd->callback([args, cmd] { run_extract(*args, *cmd); });
}

}  // namespace eg::cli
