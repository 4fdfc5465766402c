// `edgegroups brick`: convert a volume file into a bricked OpenVDB file with the per-brick
// value ranges the out-of-core extraction uses (io/vdb_volume.h).
#include <cstdio>
#include <iostream>
#include <string>

#include "edgegroups/edgegroups.h"
#include "io/vdb_volume.h"
#include "tools/cli.h"
#include "tools/cli_paths.h"
#include "tools/cli_volume_args.h"

namespace eg::cli {
namespace {

struct BrickArgs {
  std::string input, output;
  VolumeArgs volume;  // --dims, --type, --spacing, --origin (tools/cli_volume_args.h)
  int brick = 64;
  int tile = 0;  // 0: the library's default (io::VdbWriteOptions::tile)
  std::string compression = "blosc";
  bool quiet = false;
  bool no_apron = false;
  bool no_index = false;
};

void run_brick(const BrickArgs& a) {
  check_distinct_files({{"the input", a.input, false}, {"-o", a.output, true}});
  io::VdbWriteOptions options;
  options.brick = a.brick;
  options.tile = a.tile;
  options.apron = !a.no_apron;
  options.index = !a.no_index;
  options.compression = *io::parse_vdb_compression(a.compression);  // checked by CLI11
  const io::VdbWriteReport r =
      io::convert_to_vdb(a.input, read_options(a.volume), a.output, options, progress_bar(progress_enabled(a.quiet), "bricking"));
  if (a.quiet) return;
  char line[400];
  std::snprintf(line, sizeof line,
                "wrote %s: %lld x %lld x %lld %s (%lld voxels), %lld bricks of %d, %lld leaves, %lld tiles, "
                "%lld tile grid%s of %lld, %.2f MB in, %.2f MB out, %.2f s, %.1f MB/s\n",
                a.output.c_str(), (long long)r.dims[0], (long long)r.dims[1], (long long)r.dims[2],
                voxel_type_name(r.type), (long long)(r.dims[0] * r.dims[1] * r.dims[2]), (long long)r.bricks, a.brick,
                (long long)r.leaves, (long long)r.tiles, (long long)r.grids, r.grids == 1 ? "" : "s", (long long)r.tile, r.bytes_in / 1e6,
                r.bytes_out / 1e6, r.seconds, r.mb_per_second);
  std::cout << line;
}

}  // namespace

void add_brick_command(CLI::App& app) {
  auto args = std::make_shared<BrickArgs>();
  CLI::App* cmd = app.add_subcommand("brick", "Convert a volume into a bricked OpenVDB file for out-of-core extraction");
  cmd->footer(
      "Reads any input extract reads, a few slices at a time (memory stays at two layers of tiles:\n"
      "one read while the other is written; about 600 MiB for a 2048 x 2048 cross-section),\n"
      "and writes an OpenVDB file holding the exact voxel values (uint8..int16 and float32 as float\n"
      "grids, int32 as int32, uint32 as int64, float64 as double), uniform regions as tiles, and the\n"
      "[min, max] of every brick, so `extract` reads only the bricks the isosurface crosses.\n"
      "Each tile of 64^3 samples (whole bricks) is its own grid, so a tile is read with one read,\n"
      "with an apron of 1 sample below and 2 above, so that a brick with its halo reads one tile.\n"
      "An index of the grids' positions at the start of the file lets `extract` open it with one read.\n"
      "The output is written to a temporary file and renamed: a failure leaves nothing.\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error.");
  cmd->add_option("input", args->input, "Volume file to read (.raw, .raw.gz, .nrrd, .nhdr, .mhd, .mha)")->required();
  cmd->add_option("-o,--output", args->output, "OpenVDB file to write (.vdb)")->required();
  // The range of sizes is the library's rule (io::write_vdb's options check): one home.
  cmd->add_option("--brick", args->brick,
                  "Cells per brick edge for the stored value ranges: a multiple of 8 from 8 to 4096 "
                  "(extract reads the ranges when its --brick is the same)")
      ->capture_default_str();
  cmd->add_option("--tile", args->tile,
                  "Samples per tile edge (one grid per tile): a multiple of --brick up to 4096; larger tiles "
                  "make a smaller file (the apron of each tile, 1 sample below and 2 above, costs less), and each read a larger "
                  "one. Default: 64 (one brick of 64, two of 32)");
  cmd->add_option("--compression", args->compression, "Compression of the voxel data: blosc, zip or none")
      ->check(CLI::IsMember({"blosc", "zip", "none"}))
      ->capture_default_str();
  cmd->add_flag("--no-apron", args->no_apron,
                "Tiles without their apron: a smaller file, but a brick read with a halo (normals, Macet, "
                "the repair pass) then reads neighbouring tiles too");
  cmd->add_flag("--no-index", args->no_index,
                "No grid index in the file metadata: opening the file then reads every tile's descriptor "
                "(one small random read per tile, slow with a cold page cache) instead of the index");
  add_volume_options(cmd, args->volume);
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no summary on stdout");
  cmd->callback([args] { run_brick(*args); });
}

}  // namespace eg::cli
