#include "accel/span_index.h"

#include <algorithm>
#include <cmath>

#include "edgegroups/edgegroups.h"

namespace eg {

SpanIndex::SpanIndex(const std::vector<ValueSpan>& spans) : spans_(spans), count_(spans.size()) {
  if (spans.size() > UINT32_MAX) throw Error(ErrorCode::Unsupported, "more than 2^32 - 1 bricks");
  std::vector<std::uint32_t> ids;
  for (std::uint32_t i = 0; i < spans.size(); ++i)
    if (!std::isnan(spans[i].lo) && !std::isnan(spans[i].hi) && spans[i].lo < spans[i].hi) ids.push_back(i);
  root_ = build(ids, spans_);
}

// Splits at the median endpoint: spans left of it go left, right of it go right, the
// rest stay in the node (each span lands in exactly one node).
std::int32_t SpanIndex::build(std::vector<std::uint32_t>& ids, const std::vector<ValueSpan>& spans) {
  if (ids.empty()) return -1;
  std::vector<double> ends;
  ends.reserve(2 * ids.size());
  for (std::uint32_t i : ids) ends.push_back(spans[i].lo), ends.push_back(spans[i].hi);
  std::nth_element(ends.begin(), ends.begin() + std::ptrdiff_t(ends.size() / 2), ends.end());
  const double centre = ends[ends.size() / 2];
  std::vector<std::uint32_t> left, right, here;
  for (std::uint32_t i : ids) (spans[i].hi < centre ? left : spans[i].lo > centre ? right : here).push_back(i);
  Node node;
  node.centre = centre;
  node.by_lo_begin = std::uint32_t(by_lo_.size());
  node.by_hi_begin = std::uint32_t(by_hi_.size());
  std::sort(here.begin(), here.end(), [&](auto a, auto b) { return spans[a].lo < spans[b].lo || (spans[a].lo == spans[b].lo && a < b); });
  by_lo_.insert(by_lo_.end(), here.begin(), here.end());
  std::sort(here.begin(), here.end(), [&](auto a, auto b) { return spans[a].hi > spans[b].hi || (spans[a].hi == spans[b].hi && a < b); });
  by_hi_.insert(by_hi_.end(), here.begin(), here.end());
  node.by_lo_end = std::uint32_t(by_lo_.size());
  ids.clear();
  ids.shrink_to_fit();
  const std::int32_t index = std::int32_t(nodes_.size());
  nodes_.push_back(node);
  const std::int32_t l = build(left, spans);
  const std::int32_t r = build(right, spans);
  nodes_[std::size_t(index)].left = l;
  nodes_[std::size_t(index)].right = r;
  return index;
}

std::vector<std::uint32_t> SpanIndex::active(double v) const {
  std::vector<std::uint32_t> out;
  if (std::isnan(v)) return out;
  for (std::int32_t n = root_; n >= 0;) {
    const Node& node = nodes_[std::size_t(n)];
    const std::uint32_t count = node.by_lo_end - node.by_lo_begin;
    if (v <= node.centre) {
      // Every span here has hi >= centre >= v: it is active when lo < v.
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t id = by_lo_[node.by_lo_begin + k];
        if (!(spans_[id].lo < v)) break;
        out.push_back(id);
      }
      n = node.left;
    } else {
      // Every span here has lo <= centre < v: it is active when v <= hi.
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t id = by_hi_[node.by_hi_begin + k];
        if (!(v <= spans_[id].hi)) break;
        out.push_back(id);
      }
      n = node.right;
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<ValueSpan> value_spans(const BrickRanges& ranges) {
  std::vector<ValueSpan> spans(ranges.min.size());
  for (std::size_t i = 0; i < spans.size(); ++i) spans[i] = {ranges.min[i], ranges.max[i]};
  return spans;
}

}  // namespace eg
