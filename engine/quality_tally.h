// The per-triangle statistics of a mesh accumulated piece by piece: the radius-ratio
// part of eg::QualityReport and the edge groups of eg::EdgeGroupReport. One home for
// both paths: measure_quality adds a whole mesh at once, an out-of-core extraction adds
// each brick's triangles as they stream, and both give the same numbers whatever the
// order of the triangles:
// - min, below_0_1, degenerate and the 20-bin histogram are counts and extrema;
// - the mean sums q in fixed point (2^-40 units), exactly, in any order;
// - p01 is read from a histogram of 2^16 bins over [0, 1]: the lowest q of the bin that
//   holds the triangle at rank floor(0.01 (n - 1)), so it is exact unless that bin holds
//   several values, and always within 2^-16 of exact;
// - the 1000 worst triangles of the edge-group report are the lowest (q, group) pairs.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

// What measure_triangles gives for each triangle.
struct TriangleMeasures {
  Buffer<double> quality;          // radius ratio
  Buffer<std::uint8_t> degenerate; // 2 * area <= 1e-12 * (longest side)^2
};

// Radius ratio and degeneracy of triangles [0, count) of `triangles` (3 ids each into
// `positions`, 3 floats per vertex), in parallel in the caller's arena.
TriangleMeasures measure_triangles(const float* positions, const std::uint32_t* triangles, std::size_t count);

class QualityTally {
 public:
  static constexpr std::size_t kWorst = 1000;
  // groups: the cell's edge-group count (0: no edge-group statistics).
  explicit QualityTally(int groups = 0, std::size_t worst_count = kWorst);

  // Adds `count` triangles: their measures, and their edge groups (null when there are
  // no group statistics). Throws Error(InvalidArgument) for a group out of range.
  void add(const TriangleMeasures& measures, const std::uint8_t* groups, std::size_t count);

  std::size_t triangles() const { return count_; }
  // The radius-ratio fields of a QualityReport (min, p01, mean, below_0_1, degenerate,
  // histogram; all 0 when no triangle came).
  void fill(QualityReport& report) const;
  EdgeGroupReport edge_groups() const;

 private:
  static constexpr int kFineBins = 1 << 16;
  int groups_;
  std::size_t worst_count_;
  std::size_t count_ = 0;
  double min_ = 1.0;
  unsigned __int128 sum_ = 0;  // q in units of 2^-40
  std::size_t below_0_1_ = 0, degenerate_ = 0;
  std::array<std::size_t, 20> histogram_{};
  std::vector<std::uint64_t> fine_;   // kFineBins counts
  std::vector<double> fine_min_;      // lowest q per fine bin
  std::vector<std::size_t> by_group_;
  struct Worst {
    double q;
    std::uint8_t group;
    bool operator<(const Worst& o) const { return q != o.q ? q < o.q : group < o.group; }
  };
  std::vector<Worst> worst_;  // a max-heap of the lowest worst_count_ (q, group)
};

// The edge groups of a mesh with face groups (Error(InvalidArgument) without them or for
// a group out of range).
EdgeGroupReport edge_group_histogram(const Mesh& mesh, int groups = 8, std::size_t worst_count = QualityTally::kWorst);

}  // namespace eg
