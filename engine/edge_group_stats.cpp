#include "engine/edge_group_stats.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include "engine/quality.h"

namespace eg {

EdgeGroupHistogram edge_group_histogram(const Mesh& mesh, std::size_t worst_count) {
  EdgeGroupHistogram h;
  const std::size_t n = mesh.triangle_count();
  if (mesh.face_groups.size() != n) throw Error(ErrorCode::InvalidArgument, "the mesh has no face groups");
  for (std::uint8_t g : mesh.face_groups) ++h.all[g & 7];
  const std::vector<double> q = triangle_qualities(mesh);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  const std::size_t k = std::min(worst_count, n);
  auto lower = [&](std::size_t a, std::size_t b) { return q[a] < q[b] || (q[a] == q[b] && a < b); };
  std::nth_element(order.begin(), order.begin() + std::ptrdiff_t(k), order.end(), lower);
  for (std::size_t i = 0; i < k; ++i) ++h.worst[mesh.face_groups[order[i]] & 7];
  return h;
}

}  // namespace eg
