// The `edgegroups` executable: argument parsing and error reporting, nothing else.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "edgegroups/edgegroups.h"
#include "tools/cli.h"
#include "tools/cli_signals.h"

namespace eg::cli {
bool progress_enabled(bool quiet) { return !quiet && isatty(STDERR_FILENO); }

ProgressCallback progress_bar(bool enabled, const char* label) {
  if (!enabled) return {};
  constexpr int kWidth = 30;
  const auto start = std::chrono::steady_clock::now();
  const std::string blank(std::strlen(label) + kWidth + 8, ' ');
  return [start, label, blank, shown = false, last = -1](double f) mutable {
    if (!shown && std::chrono::steady_clock::now() - start < std::chrono::seconds(1)) return true;
    shown = true;
    const int percent = int(std::lround(100 * f));
    if (percent == last) return true;  // redraw only what changed
    last = percent;
    const int filled = int(kWidth * std::min(1.0, std::max(0.0, f)));
    std::fprintf(stderr, "\r%s [%s%s] %3d%%", label, std::string(std::size_t(filled), '#').c_str(),
                 std::string(std::size_t(kWidth - filled), ' ').c_str(), percent);
    if (f >= 1.0) std::fprintf(stderr, "\r%s\r", blank.c_str());
    std::fflush(stderr);
    return true;
  };
}
}  // namespace eg::cli

namespace {
// An error message as one line of plain text: line breaks, tabs and other control bytes
// escaped (messages quote file names and other tools' texts).
std::string one_line(const std::string& message) {
  static const char kHex[] = "0123456789abcdef";
  std::string s;
  for (const char ch : message) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7f) {
      s += ch;
    } else {
      s += "\\x";
      s += kHex[c >> 4];
      s += kHex[c & 15];
    }
  }
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace eg::cli;
  install_signal_handlers();  // unfinished writes leave nothing behind (tools/cli_signals.h)
  CLI::App app{
      "edgegroups: isosurface extraction with Marching Cubes and the edge-group analysis of\n"
      "Dietrich et al. (IEEE Vis 2008). Run `edgegroups <command> --help` for a command's flags.",
      "edgegroups"};
  app.set_version_flag("--version", std::string("edgegroups ") + eg::version());
  app.require_subcommand(1);
  add_extract_command(app);
  add_quality_command(app);
  add_groups_command(app);
  add_brick_command(app);
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands({})) {
      known |= sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "edgegroups: unknown command '" << argv[1] << "' (commands: " << names << "; see --help)\n";
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "edgegroups: " << one_line(e.what()) << " (see --help)\n";
    return kExitUsage;
  } catch (const eg::Error& e) {
    std::cerr << "edgegroups: " << one_line(e.what()) << "\n";
    return e.code() == eg::ErrorCode::Internal ? kExitFailure : kExitUsage;
  } catch (const std::bad_alloc&) {
    std::cerr << "edgegroups: out of memory\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "edgegroups: internal error: " << one_line(e.what()) << "\n";
    return kExitFailure;
  }
  return kExitOk;
}
