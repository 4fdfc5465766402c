#include "engine/quality_tally.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/mesh_check.h"
#include "engine/quality.h"

namespace eg {

TriangleMeasures measure_triangles(const float* positions, const std::uint32_t* triangles, std::size_t count) {
  TriangleMeasures m;
  m.quality.resize(count);
  m.degenerate.resize(count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f != r.end(); ++f) {
      const std::uint32_t* t = triangles + 3 * f;
      const TriangleShape s = triangle_shape(positions + 3 * std::size_t(t[0]), positions + 3 * std::size_t(t[1]),
                                             positions + 3 * std::size_t(t[2]));
      m.quality[f] = s.quality;
      m.degenerate[f] = s.degenerate;
    }
  });
  return m;
}

QualityTally::QualityTally(int groups, std::size_t worst_count)
    : groups_(groups), worst_count_(worst_count), fine_(kFineBins, 0), fine_min_(kFineBins, 1.0),
      by_group_(std::size_t(std::max(groups, 0)), 0) {
  if (groups < 0 || groups > 256) throw Error(ErrorCode::InvalidArgument, "the group count must be in 0..256");
}

void QualityTally::add(const TriangleMeasures& m, const std::uint8_t* groups, std::size_t count) {
  constexpr double kUnit = 1099511627776.0;  // 2^40
  for (std::size_t f = 0; f < count; ++f) {
    const double q = m.quality[f];
    min_ = std::min(min_, q);
    sum_ += static_cast<unsigned __int128>(std::llround(q * kUnit));
    below_0_1_ += q < 0.1;
    degenerate_ += m.degenerate[f];
    ++histogram_[std::size_t(histogram_bin(q))];
    const std::size_t fine = std::min<std::size_t>(kFineBins - 1, std::size_t(q * kFineBins));
    ++fine_[fine];
    fine_min_[fine] = std::min(fine_min_[fine], q);
  }
  count_ += count;
  if (groups_ == 0) return;
  if (!groups && count > 0) throw Error(ErrorCode::InvalidArgument, "the mesh has no face groups");
  for (std::size_t f = 0; f < count; ++f) {
    const std::uint8_t g = groups[f];
    if (g >= groups_) throw Error(ErrorCode::InvalidArgument, "face group " + std::to_string(g) + " is out of range");
    ++by_group_[g];
    const Worst w{m.quality[f], g};
    if (worst_.size() < worst_count_) {
      worst_.push_back(w);
      std::push_heap(worst_.begin(), worst_.end());
    } else if (worst_count_ > 0 && w < worst_.front()) {
      std::pop_heap(worst_.begin(), worst_.end());
      worst_.back() = w;
      std::push_heap(worst_.begin(), worst_.end());
    }
  }
}

void QualityTally::fill(QualityReport& r) const {
  r.min = r.p01 = r.mean = 0.0;
  r.below_0_1 = below_0_1_;
  r.degenerate = degenerate_;
  r.histogram = histogram_;
  if (count_ == 0) return;
  r.min = min_;
  r.mean = double(sum_) / 1099511627776.0 / double(count_);
  const std::size_t k = std::size_t(std::floor(0.01 * double(count_ - 1)));  // rank of the 1st percentile
  std::size_t seen = 0;
  for (int b = 0; b < kFineBins; ++b) {
    seen += fine_[std::size_t(b)];
    if (seen > k) {
      r.p01 = fine_min_[std::size_t(b)];
      break;
    }
  }
}

EdgeGroupReport QualityTally::edge_groups() const {
  EdgeGroupReport g;
  g.all = by_group_;
  g.worst.assign(by_group_.size(), 0);
  for (const Worst& w : worst_) ++g.worst[w.group];
  return g;
}

EdgeGroupReport edge_group_histogram(const Mesh& mesh, int groups, std::size_t worst_count) {
  check_mesh(mesh, "edge_group_histogram");
  if (mesh.face_groups.size() != mesh.triangle_count()) throw Error(ErrorCode::InvalidArgument, "the mesh has no face groups");
  if (groups <= 0) throw Error(ErrorCode::InvalidArgument, "the group count must be in 1..256");
  QualityTally tally(groups, worst_count);
  const TriangleMeasures m = measure_triangles(mesh.positions.data(), mesh.triangles.data(), mesh.triangle_count());
  tally.add(m, mesh.face_groups.data(), mesh.triangle_count());
  return tally.edge_groups();
}

}  // namespace eg
