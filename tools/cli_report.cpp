#include "tools/cli_report.h"

#include <algorithm>
#include <cstdio>

#include "io/atomic_file.h"

namespace eg::cli {

nlohmann::json quality_json(const QualityReport& r) {
  return {
      {"triangles", r.triangles},
      {"vertices", r.vertices},
      {"quality",
       {{"min", r.min},
        {"p01", r.p01},
        {"mean", r.mean},
        {"below_0_1", r.below_0_1},
        {"degenerate", r.degenerate},
        {"histogram", r.histogram}}},
      {"topology",
       {{"boundary_edges", r.boundary_edges},
        {"nonmanifold_edges", r.nonmanifold_edges},
        {"duplicate_vertices", r.duplicate_vertices},
        {"edges", r.edges},
        {"euler_characteristic", r.euler_characteristic},
        {"unreferenced_vertices", r.unreferenced_vertices}}},
  };
}

namespace {

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

double percent(std::size_t part, std::size_t whole) { return whole ? 100.0 * double(part) / double(whole) : 0.0; }

}  // namespace

std::string quality_text(const QualityReport& r) {
  std::string s;
  s += "mesh: " + std::to_string(r.triangles) + " triangles, " + std::to_string(r.vertices) + " vertices\n";
  s += "radius ratio (1 = equilateral, 0 = degenerate):\n";
  s += format("  min %.4f   p01 %.4f   mean %.4f\n", r.min, r.p01, r.mean);
  s += "  below 0.1: " + std::to_string(r.below_0_1) + format(" (%.2f%%)", percent(r.below_0_1, r.triangles)) +
       "   degenerate (zero area): " + std::to_string(r.degenerate) + "\n";
  // Bars scaled to the fullest bin; a non-empty bin always shows at least one mark.
  const std::size_t peak = *std::max_element(r.histogram.begin(), r.histogram.end());
  constexpr std::size_t kWidth = 40;
  for (int b = 0; b < 20; ++b) {
    const std::size_t n = r.histogram[b];
    const std::size_t bar = peak ? std::max<std::size_t>(n > 0, n * kWidth / peak) : 0;
    s += format("  %.2f-%.2f |", b * 0.05, (b + 1) * 0.05) + std::string(bar, '#') + std::string(kWidth - bar, ' ') +
         "| " + std::to_string(n) + "\n";
  }
  s += "topology: " + std::to_string(r.edges) + " edges, euler characteristic " +
       std::to_string(r.euler_characteristic) + "\n";
  s += "  boundary edges " + std::to_string(r.boundary_edges) + ", non-manifold edges " +
       std::to_string(r.nonmanifold_edges) + "\n";
  s += "  duplicate vertices " + std::to_string(r.duplicate_vertices) + ", unreferenced vertices " +
       std::to_string(r.unreferenced_vertices) + "\n";
  const bool watertight = r.triangles > 0 && r.boundary_edges == 0 && r.nonmanifold_edges == 0;
  s += std::string("  watertight: ") + (watertight ? "yes" : "no") + "\n";
  return s;
}

nlohmann::json repair_json(bool enabled, double threshold, const ExtractStats::Repair& r) {
  return {{"enabled", enabled},
          {"threshold", threshold},
          {"vertices_changed", r.vertices_changed},
          {"passes", r.passes},
          {"seconds", r.seconds},
          {"foldovers", r.foldovers}};
}

std::string repair_text(bool enabled, const ExtractStats::Repair& r) {
  if (!enabled) return "";
  return "repair: " + std::to_string(r.vertices_changed) + " vertices changed in " + std::to_string(r.passes) +
         " passes" + format(" (%.3f s)", r.seconds) + ", fold-overs left " + std::to_string(r.foldovers) + "\n";
}

void write_json_file(const std::string& path, const nlohmann::json& json) {
  io::AtomicFile file(path);
  file.write(json.dump(2) + "\n");
  file.commit();
}

}  // namespace eg::cli
