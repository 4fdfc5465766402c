// The quality report as the tools show it: JSON (a contract scripts rely on; keys may be
// added, never renamed) and a compact text form for people.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"

namespace eg::cli {

// {"triangles", "vertices",
//  "quality": {"min", "p01", "mean", "below_0_1", "degenerate", "histogram" (20 counts)},
//  "topology": {"boundary_edges", "nonmanifold_edges", "duplicate_vertices", "edges",
//               "euler_characteristic", "unreferenced_vertices"}}
nlohmann::json quality_json(const QualityReport& report);

// A few lines: counts, radius ratio statistics with a 20-bin bar histogram, topology and
// whether the mesh is watertight (no boundary and no non-manifold edges).
std::string quality_text(const QualityReport& report);

// The repair pass's block: {"enabled", "threshold", "vertices_changed", "passes",
// "seconds", "foldovers"} (all counts 0 when it did not run).
nlohmann::json repair_json(bool enabled, double threshold, const ExtractStats::Repair& repair);
// One line for people; empty when the pass did not run.
std::string repair_text(bool enabled, const ExtractStats::Repair& repair);

// Writes json (2-space indent, trailing newline) through io::AtomicFile: all or nothing.
void write_json_file(const std::string& path, const nlohmann::json& json);

}  // namespace eg::cli
