// The paper's Figure 3 for one mesh: how its triangles spread over the edge groups, and
// how its worst triangles do. Works for any cell's groups (cube 8, Kuhn 10, BCC 4).
#pragma once

#include <cstddef>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

struct EdgeGroupHistogram {
  std::vector<std::size_t> all;    // triangles per edge group (0 .. groups-1)
  std::vector<std::size_t> worst;  // the same over the `worst_count` lowest radius ratios
};

// Needs mesh.face_groups (ExtractOptions::face_groups). The worst triangles are the
// lowest q, ties broken by triangle index, so the result is deterministic. Throws
// Error(InvalidArgument) when the mesh has no face groups or one is out of range.
EdgeGroupHistogram edge_group_histogram(const Mesh& mesh, int groups = 8, std::size_t worst_count = 1000);

}  // namespace eg
