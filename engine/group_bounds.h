// Quality bounds of the edge groups of the cube (the paper's Tables 1 and 4), and the
// generic machinery behind them: statistics of the radius ratio of any family of triangles
// parameterised by t in [0, 1]^3 (used for the tetrahedral cells too, engine/tet_groups.h).
//
// A group's representative triple (A, B, C) (group_representative) has cut points
// c_i = start_i + t_i (end_i - start_i), t in [0, 1]^3. Table 1 is the radius ratio of
// (c_A, c_B, c_C). Table 4 ("transformed", Macet as a projection, docs/paper_notes.md §4) takes,
// for the linear field whose isosurface is the plane P through the three cut points,
// each edge's midpoint projected onto P: m_i - ((m_i - c_i) . n) n. Statistics do not
// depend on the representative: a cube symmetry only permutes and flips the t_i.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <vector>

#include "engine/quality.h"

namespace eg {

inline constexpr int kDefaultSamplesPerAxis = 101;

struct GroupStats {
  int group = 0;
  double min = 0.0, max = 0.0;  // over [0, 1]^3: best samples refined by local search
  double mean = 0.0;            // under uniform t, from the sample grid
  double below_0_05 = 0.0, below_0_1 = 0.0, below_0_2 = 0.0;  // fractions of [0, 1]^3
  std::array<double, 20> histogram{};  // fractions in 20 equal bins of q, summing to 1
};

// Radius ratio of the group's triangle at t (transformed: the projected midpoints).
// NaN when transformed and the cut points are collinear (no plane). Throws
// Error(InvalidArgument) for a group outside 0..7.
double group_triangle_quality(int group, const std::array<double, 3>& t, bool transformed);

struct QualityExtremum {
  double q = 0.0;
  std::array<double, 3> t{};
};
struct GroupExtrema {
  QualityExtremum min, max;
};

// Mean, fractions and histogram come from the midpoints of samples_per_axis^3 equal
// cells of [0, 1]^3 (never on a face of the box, where planes can degenerate); min and
// max are the best of those samples and of the box's corners, refined by a bounded
// Nelder-Mead search. Throws Error(InvalidArgument) unless samples_per_axis is in
// 2..1000. Deterministic for any thread count.
GroupStats group_bounds(int group, bool transformed, int samples_per_axis, GroupExtrema* where = nullptr);
std::vector<GroupStats> cube_group_bounds(bool transformed, int samples_per_axis = kDefaultSamplesPerAxis);

// ---- the generic machinery -------------------------------------------------------------

using Triangle3d = std::array<Point3d, 3>;

// A family of triangles: the triangle at t in [0, 1]^3, or nullopt where there is none (such
// t are skipped by the statistics and count as +infinity / -infinity for the searches).
using TriangleFamilyFn = std::function<std::optional<Triangle3d>(const std::array<double, 3>& t)>;

// Vertex i at start[i] + t_i (end[i] - start[i]): cut points moving along three segments.
TriangleFamilyFn cut_point_family(const std::array<Point3d, 3>& start, const std::array<Point3d, 3>& end);

// The statistics of the radius ratio over the family, computed as group_bounds describes
// (group_bounds is this applied to the cube group's family). The result's group is 0.
// Throws Error(InvalidArgument) unless samples_per_axis is in 2..1000, Error(Internal) when
// no sample has a triangle. Deterministic for any thread count.
GroupStats triangle_family_bounds(const TriangleFamilyFn& family, int samples_per_axis,
                                  GroupExtrema* where = nullptr);

}  // namespace eg
