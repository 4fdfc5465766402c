#include "engine/edge_group_stats.h"

#include <algorithm>
#include <numeric>
#include <string>

#include "engine/quality.h"

namespace eg {

EdgeGroupHistogram edge_group_histogram(const Mesh& mesh, int groups, std::size_t worst_count) {
  const std::size_t n = mesh.triangle_count();
  if (mesh.face_groups.size() != n) throw Error(ErrorCode::InvalidArgument, "the mesh has no face groups");
  if (groups <= 0 || groups > 256) throw Error(ErrorCode::InvalidArgument, "the group count must be in 1..256");
  EdgeGroupHistogram h;
  h.all.assign(std::size_t(groups), 0);
  h.worst.assign(std::size_t(groups), 0);
  for (std::uint8_t g : mesh.face_groups) {
    if (g >= groups) throw Error(ErrorCode::InvalidArgument, "face group " + std::to_string(g) + " is out of range");
    ++h.all[g];
  }
  const std::vector<double> q = triangle_qualities(mesh);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  const std::size_t k = std::min(worst_count, n);
  auto lower = [&](std::size_t a, std::size_t b) { return q[a] < q[b] || (q[a] == q[b] && a < b); };
  std::nth_element(order.begin(), order.begin() + std::ptrdiff_t(k), order.end(), lower);
  for (std::size_t i = 0; i < k; ++i) ++h.worst[mesh.face_groups[order[i]]];
  return h;
}

}  // namespace eg
