// The edgegroups command line: one file per subcommand (tools/cli_<name>.cpp), each
// adding itself to the CLI11 app. Subcommands report failures by throwing eg::Error;
// tools/edgegroups.cpp turns that into one line on stderr and an exit code.
#pragma once

#include <CLI/CLI.hpp>

#include "edgegroups/edgegroups.h"

namespace eg::cli {

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // internal errors
inline constexpr int kExitUsage = 2;    // usage and input errors (bad flags, bad files)

void add_extract_command(CLI::App& app);  // tools/cli_extract.cpp
void add_quality_command(CLI::App& app);  // tools/cli_quality.cpp
void add_groups_command(CLI::App& app);   // tools/cli_groups.cpp
void add_brick_command(CLI::App& app);    // tools/cli_brick.cpp

// True when progress should be drawn: stderr is a terminal and --quiet was not given.
bool progress_enabled(bool quiet);

// A progress bar "LABEL [#########      ]  42%" on stderr, redrawn in place once the
// work has taken a second (short runs stay quiet) and erased at 100%; an empty callback
// when `enabled` is false.
ProgressCallback progress_bar(bool enabled, const char* label);

}  // namespace eg::cli
