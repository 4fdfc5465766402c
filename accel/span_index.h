// Which bricks are active at an isovalue: a static interval tree over the bricks' value
// ranges (Edelsbrunner's centered interval tree; the span-space idea of Livnat et al.).
// A brick whose samples span [lo, hi] is active at v when lo < v <= hi: with Bourke's
// rule (below = value < v) it then has samples on both sides. Queries cost
// O(log n + k log k) for k active bricks (the k log k sorts the answer, so it is
// deterministic).
#pragma once

#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

struct ValueSpan {
  double lo = 0.0, hi = 0.0;  // min and max sample of a brick
};

class SpanIndex {
 public:
  // Brick i has spans[i]. Spans with NaN ends are never active.
  explicit SpanIndex(const std::vector<ValueSpan>& spans);

  // Ids of the bricks active at v, ascending.
  std::vector<std::uint32_t> active(double v) const;
  std::size_t size() const noexcept { return count_; }

 private:
  struct Node {
    double centre = 0.0;
    std::uint32_t by_lo_begin = 0, by_lo_end = 0;  // spans containing centre, by lo ascending
    std::uint32_t by_hi_begin = 0;                 // the same spans, by hi descending
    std::int32_t left = -1, right = -1;
  };
  std::int32_t build(std::vector<std::uint32_t>& ids, const std::vector<ValueSpan>& spans);

  std::vector<Node> nodes_;
  std::vector<std::uint32_t> by_lo_, by_hi_;  // ids; node ranges are parallel in both
  std::vector<ValueSpan> spans_;
  std::int32_t root_ = -1;
  std::size_t count_ = 0;
};

// The stored or computed brick ranges as the index takes them.
std::vector<ValueSpan> value_spans(const BrickRanges& ranges);

}  // namespace eg
