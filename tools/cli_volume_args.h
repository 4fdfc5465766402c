// Volume inputs shared by the subcommands that read a volume (extract, brick, quality
// --volume): the raw-file flags --dims/--type/--spacing/--origin, --grid and
// --allow-external-data, and the isovalue as text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "edgegroups/edgegroups.h"

namespace eg::cli {

struct VolumeArgs {
  std::vector<std::int64_t> dims;
  std::string type;
  std::vector<double> spacing, origin;
  std::string grid;                  // --grid NAME: the grid of a .vdb file
  bool allow_external_data = false;  // --allow-external-data: header data files anywhere
};

// Adds --dims, --type, --spacing, --origin, --grid and --allow-external-data to cmd,
// storing into args (which must outlive the parse). Returns the options in that order,
// e.g. for ->needs().
std::vector<CLI::Option*> add_volume_options(CLI::App* cmd, VolumeArgs& args);

// The flags as ReadOptions; throws Error(InvalidArgument) on an unknown voxel type.
ReadOptions read_options(const VolumeArgs& args);

// An isovalue given as `flag` TEXT: a finite number, else Error(InvalidArgument)
// "--iso must be a finite number, got 'nan'" (CLI11 would take "" as 0 and nan or inf
// as numbers).
double finite_isovalue(const char* flag, const std::string& text);

}  // namespace eg::cli
