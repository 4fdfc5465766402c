// `edgegroups groups`: the quality bounds of the cube's edge groups (the paper's Tables 1
// and 4) and of the BCC and Kuhn tetrahedra's (Table 5), as text or JSON.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/group_bounds.h"
#include "engine/tet_groups.h"
#include "io/report_json.h"
#include "tools/cli.h"

namespace eg::cli {
namespace {

struct GroupsArgs {
  bool json = false;
  std::string cell = "cube";
  int samples = kDefaultSamplesPerAxis;
};

// One character per bin, darker for larger fractions; any non-empty bin shows.
std::string histogram_sketch(const std::array<double, 20>& bins) {
  static const std::string shades = " .:-=+*#%@";
  const double top = *std::max_element(bins.begin(), bins.end());
  std::string out;
  for (double b : bins) {
    int level = top > 0 ? static_cast<int>(std::ceil(b / top * 9.0)) : 0;
    out += shades[std::clamp(level, 0, 9)];
  }
  return out;
}

std::string table_text(const std::string& title, const std::vector<GroupStats>& rows) {
  std::string out = title + "\n group     min     max    mean  q<0.05   q<0.1   q<0.2  histogram 0..1 (20 bins)\n";
  char line[160];
  for (const auto& s : rows) {
    std::snprintf(line, sizeof line, " %5d  %6.4f  %6.4f  %6.4f  %6.4f  %6.4f  %6.4f  |%s|\n", s.group, s.min,
                  s.max, s.mean, s.below_0_05, s.below_0_1, s.below_0_2, histogram_sketch(s.histogram).c_str());
    out += line;
  }
  return out;
}

void run_groups(const GroupsArgs& a) {
  const bool all = a.cell == "all";
  const std::string grid = std::to_string(a.samples) + "^3 samples";
  nlohmann::ordered_json out;
  std::string text;
  if (all || a.cell == "cube") {
    const auto cube = cube_group_bounds(false, a.samples);
    const auto transformed = cube_group_bounds(true, a.samples);
    out["cube"] = io::group_stats_json(cube);
    out["cube_transformed"] = io::group_stats_json(transformed);
    text += table_text("cube: radius ratio of the cut-point triangle (Table 1), " + grid, cube) + "\n" +
            table_text("cube_transformed: projected edge midpoints, Macet (Table 4), " + grid, transformed);
  }
  for (const Cell cell : {Cell::Bcc, Cell::Kuhn}) {
    const std::string name = cell_name(cell);
    if (!all && a.cell != name) continue;
    const auto rows = tet::tet_groups_bounds(cell, a.samples);
    out[name] = io::group_stats_json(rows);
    if (!text.empty()) text += "\n";
    text += table_text(name + ": radius ratio of the cut-point triangle (Table 5), " + grid, rows);
    const auto& groups = tet::edge_groups(cell);
    for (std::size_t g = 0; g < groups.size(); ++g)
      text += " " + std::to_string(g) + ": " + tet::describe(cell, groups[g].triples.front(), groups[g].kind) +
              ", " + std::to_string(groups[g].triples.size()) + " triple(s)\n";
  }
  if (a.json) std::cout << out.dump(2) << "\n";
  else std::cout << text;
}

}  // namespace

void add_groups_command(CLI::App& app) {
  auto args = std::make_shared<GroupsArgs>();
  CLI::App* cmd = app.add_subcommand("groups", "Print the quality bounds of the edge groups (paper Tables 1 and 4)");
  cmd->footer(
      "For each of the 8 edge groups, the radius ratio q of a triangle with one vertex on each\n"
      "of the group's three cube edges, over all cut parameters t in [0,1]^3:\n"
      "  cube              vertices at the cut points (paper Table 1);\n"
      "  cube_transformed  each vertex is its edge's midpoint projected onto the plane through\n"
      "                    the three cut points (Macet as a projection, paper Table 4).\n"
      "min and max are found by sampling and local search; mean, the fractions with q below\n"
      "0.05/0.1/0.2 and the histogram (20 equal bins over [0,1], fractions summing to 1) come\n"
      "from the centres of N^3 equal cells of [0,1]^3. docs/edge_groups.md has the details.\n"
      "--cell bcc / kuhn: the same for the edge groups of the BCC and Kuhn tetrahedra (Table 5),\n"
      "vertices at the cut points; --cell all: all four tables.\n"
      "JSON: {\"cube\": [...], \"cube_transformed\": [...]} (or {\"bcc\": [...]}, {\"kuhn\": [...]}),\n"
      "one object per group with keys group, min, max, mean, below_0_05, below_0_1, below_0_2,\n"
      "histogram.\n"
      "Exit codes: 0 success, 2 usage error, 1 internal error.");
  cmd->add_flag("--json", args->json, "Print JSON instead of text tables");
  cmd->add_option("--cell", args->cell, "Cell shape: cube (Tables 1 and 4), bcc or kuhn (Table 5), or all")
      ->check(CLI::IsMember({"cube", "bcc", "kuhn", "all"}))
      ->capture_default_str();
  cmd->add_option("--samples", args->samples, "Samples N per axis of the parameter cube (N^3 in all)")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  cmd->callback([args] { run_groups(*args); });
}

}  // namespace eg::cli
