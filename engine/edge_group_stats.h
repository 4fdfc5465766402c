// The paper's Figure 3 for one mesh: how its triangles spread over the edge groups, and
// how its worst triangles do.
#pragma once

#include <array>
#include <cstddef>

#include "edgegroups/edgegroups.h"

namespace eg {

struct EdgeGroupHistogram {
  std::array<std::size_t, 8> all{};    // triangles per edge group
  std::array<std::size_t, 8> worst{};  // the same over the `worst_count` lowest radius ratios
};

// Needs mesh.face_groups (ExtractOptions::face_groups). The worst triangles are the
// lowest q, ties broken by triangle index, so the result is deterministic.
EdgeGroupHistogram edge_group_histogram(const Mesh& mesh, std::size_t worst_count = 1000);

}  // namespace eg
