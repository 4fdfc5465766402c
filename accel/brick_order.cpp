#include "accel/brick_order.h"

#include <algorithm>

#include "accel/span_index.h"

namespace eg {

std::vector<std::uint32_t> ordered_active_bricks(const BrickGrid& grid, const BrickRanges& ranges, double isovalue,
                                                 BrickOrder order) {
  const Dims& d = grid.dims();
  if (d[0] < 2 || d[1] < 2 || d[2] < 2) return {};
  std::vector<std::uint32_t> active = SpanIndex(value_spans(ranges)).active(isovalue);
  if (order == BrickOrder::Slabs) {
    std::sort(active.begin(), active.end());
    return active;
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> coded(active.size());
  for (std::size_t i = 0; i < active.size(); ++i) coded[i] = {morton_code(grid.coords(active[i])), active[i]};
  std::sort(coded.begin(), coded.end());
  for (std::size_t i = 0; i < active.size(); ++i) active[i] = coded[i].second;
  return active;
}

}  // namespace eg
