// The dynamic table's choice (CaseTable::dynamic): which legal triangulation of a case
// polygon to use for the actual corner positions. One rule for the Marching Cubes kernel
// (polygons of one size in batches, whose loops vectorize) and the repair pass (one
// polygon at a time, engine/repair.h), so that a cell re-triangulated after its vertices
// moved gets exactly the triangles the kernel would have given it.
//
// The rule: the first legal triangulation (in polygon_triangulations order) whose worst
// radius ratio reaches kGoodTriangulation, else the one with the best worst radius ratio
// (ties: the first). Past that bar a better worst triangle changes nothing a user
// measures (the repair pass and the reports look at the bad ones), and most polygons
// reach it at once. Sides, diagonals and ratios are computed in float (the positions are
// floats), every side and every distinct triangle once.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/case_polygons.h"
#include "engine/case_table.h"
#include "engine/quality.h"

namespace eg {

inline constexpr float kGoodTriangulation = 0.5f;

// The length of a side from its coordinate differences: one expression for every side the
// kernel and the repair pass rate, so that a side has the same bits wherever it is computed.
inline float side_length(float dx, float dy, float dz) noexcept { return std::sqrt(dx * dx + dy * dy + dz * dz); }

// Radius ratio from float side lengths (radius_ratio_from_sides in float), without
// branches so that loops over many triangles vectorize. The sides are lengths: >= 0 (+0,
// never -0: a square root of a sum of squares) or NaN. A zero side needs no test of its
// own (radius_ratio_from_sides has one): with a == 0 the numerator's factors are s, u and
// -u (s = b + c, u = c - b, each rounded once; b - c rounds to exactly -u), so it is <= 0
// or NaN and the quotient is not > 0: the result is 0, as with the test. Likewise for b
// or c. Saving the three tests saves a sixth of the rating's instructions.
inline float radius_ratio_from_sides_f(float a, float b, float c) noexcept {
  const float ratio = (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c);
  return ratio > 0.0f ? (ratio < 1.0f ? ratio : 1.0f) : 0.0f;  // rounding can leave [0, 1]; NaN -> 0
}

// The radius ratio of the triangle (a, b, c) of float points, as the kernel and the
// repair pass rate the triangles they write (sides in the order of radius_ratio).
inline float radius_ratio_f(const float* a, const float* b, const float* c) noexcept {
  auto side = [](const float* u, const float* v) { return side_length(u[0] - v[0], u[1] - v[1], u[2] - v[2]); };
  return radius_ratio_from_sides_f(side(b, c), side(c, a), side(a, b));
}

// Triangles gathered one at a time (their corners copied from float positions) and rated
// by radius_ratio_f in one loop per batch, which vectorizes; the same bits as one call per
// triangle. The kernel rates every lone triangle it writes for the repair pass's list.
template <std::size_t Capacity>
struct TriangleRatioBatch {
  std::size_t count = 0;
  float x[3][Capacity], y[3][Capacity], z[3][Capacity];
  std::uint64_t cell[Capacity];  // the caller's tag of each (the kernel: its cell)
  float ratio[Capacity];         // rate()'s output

  // Adds triangle (a, b, c) of `positions` (x, y, z per vertex); true when the batch is full.
  bool add(const float* positions, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint64_t tag) {
    const std::uint32_t v[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const float* p = positions + 3 * std::size_t(v[k]);
      x[k][count] = p[0], y[k][count] = p[1], z[k][count] = p[2];
    }
    cell[count] = tag;
    return ++count == Capacity;
  }
  void rate() {
    auto side = [&](int i, int j, std::size_t t) { return side_length(x[i][t] - x[j][t], y[i][t] - y[j][t], z[i][t] - z[j][t]); };
    const std::size_t n = count;
    _Pragma("omp simd")
    for (std::size_t t = 0; t < n; ++t) ratio[t] = radius_ratio_from_sides_f(side(1, 2, t), side(2, 0, t), side(0, 1, t));
  }
};

// Polygons of one size n (4..7) with their corners in structure-of-arrays form.
template <std::size_t Capacity>
struct PolygonBatch {
  int n = 4;
  std::size_t count = 0;
  float x[CaseTable::kMaxPolygonSize][Capacity], y[CaseTable::kMaxPolygonSize][Capacity],
      z[CaseTable::kMaxPolygonSize][Capacity];
  std::uint64_t legal[Capacity];  // CaseTable::Polygon::legal of each
  // Outputs.
  std::uint8_t index[Capacity];  // into polygon_triangulations(n)
  float worst[Capacity];         // the chosen triangulation's worst radius ratio
};

// The sides of a polygon of n corners (pairs of corners) and, per distinct triangle of
// its triangulations (triangulation_index), the three sides.
struct PolygonSides {
  int pairs = 0;
  std::array<std::array<std::uint8_t, 2>, 21> pair{};
  std::vector<std::array<std::uint8_t, 3>> triangle_sides;  // sides (b c), (c a), (a b) of each triangle
  std::vector<std::uint8_t> first_pairs;  // the sides the first triangulation's triangles use, ascending
};
const PolygonSides& polygon_sides(int n);

// In order over the triangulations of polygons of Triangles + 2 corners, from the
// ratios q of their distinct triangles: each one's worst triangle w, and whether it is
// taken (legal, not past a good one, better than the best so far); writes b.index and
// b.worst. The triangle count is a template parameter so that one loop over p per
// triangulation, with the triangles unrolled, makes w and the choice; every loop over
// p vectorizes (one width: 32 bits).
template <int Triangles, std::size_t Capacity>
void take_triangulations(PolygonBatch<Capacity>& b, const float (*q)[Capacity]) {
  const std::size_t count = b.count;
  const TriangulationIndex& index = triangulation_index(Triangles + 2);
  float best[Capacity];
  std::int32_t done[Capacity], chosen[Capacity], legal[Capacity];
  for (std::size_t p = 0; p < count; ++p) best[p] = -1.0f, done[p] = 0, chosen[p] = 0;
  for (std::size_t k = 0; k < index.uses.size(); ++k) {
    const float* qt[Triangles];
    for (int i = 0; i < Triangles; ++i) qt[i] = q[index.uses[k][std::size_t(i)]];
    for (std::size_t p = 0; p < count; ++p) legal[p] = std::int32_t((b.legal[p] >> k) & 1);
    const std::int32_t kk = std::int32_t(k);
    _Pragma("omp simd")
    for (std::size_t p = 0; p < count; ++p) {
      float w = qt[0][p];
      for (int i = 1; i < Triangles; ++i) w = qt[i][p] < w ? qt[i][p] : w;
      const std::int32_t better = w > best[p];
      const std::int32_t take = better & legal[p] & (done[p] ^ 1);
      best[p] = take != 0 ? w : best[p];
      chosen[p] = take != 0 ? kk : chosen[p];
      const std::int32_t good = best[p] >= kGoodTriangulation;
      done[p] = done[p] | (good & legal[p]);
    }
  }
  for (std::size_t p = 0; p < count; ++p) b.index[p] = std::uint8_t(chosen[p]);
  for (std::size_t p = 0; p < count; ++p) b.worst[p] = best[p];
}

// The rule over every triangulation of polygons [0, b.count) of b: every side and every
// distinct triangle rated once.
template <std::size_t Capacity>
void choose_among_all(PolygonBatch<Capacity>& b) {
  const std::size_t count = b.count;
  const PolygonSides& sides = polygon_sides(b.n);
  float d[21][Capacity];
  for (int k = 0; k < sides.pairs; ++k) {
    const int i = sides.pair[std::size_t(k)][0], j = sides.pair[std::size_t(k)][1];
    _Pragma("omp simd")
    for (std::size_t p = 0; p < count; ++p) d[k][p] = side_length(b.x[i][p] - b.x[j][p], b.y[i][p] - b.y[j][p], b.z[i][p] - b.z[j][p]);
  }
  float q[35][Capacity];
  for (std::size_t t = 0; t < sides.triangle_sides.size(); ++t) {
    const auto& s = sides.triangle_sides[t];
    _Pragma("omp simd")
    for (std::size_t p = 0; p < count; ++p) q[t][p] = radius_ratio_from_sides_f(d[s[0]][p], d[s[1]][p], d[s[2]][p]);
  }
  switch (b.n) {
    case 4: return take_triangulations<2>(b, q);
    case 5: return take_triangulations<3>(b, q);
    case 6: return take_triangulations<4>(b, q);
    default: return take_triangulations<5>(b, q);
  }
}

// Chooses the triangulation of every polygon of the batch (the rule above). A quad takes
// its first triangulation almost always: it is legal for every quad of the classic
// polygons and reaches the bar for all but a few in 10^5 (gyroid, noisy, Bonsai). So a
// batch of quads rates that one first, with only its own sides and triangles, and a quad
// for which it is illegal or misses the bar goes through choose_among_all (its corners
// copied into a batch of such quads). Larger polygons miss the bar with their first
// triangulation for most (pentagons 70-85 %), so they are rated in full at once. Each side
// and triangle is the same expression on the same corners either way: the worst ratios and
// the choice have the same bits as rating every triangulation of every polygon.
template <std::size_t Capacity>
void choose_triangulations(PolygonBatch<Capacity>& b) {
  if (b.n != 4) return choose_among_all(b);
  const std::size_t count = b.count;
  const PolygonSides& sides = polygon_sides(b.n);
  const TriangulationIndex& index = triangulation_index(b.n);
  float d[21][Capacity];
  for (const std::uint8_t k : sides.first_pairs) {
    const int i = sides.pair[k][0], j = sides.pair[k][1];
    _Pragma("omp simd")
    for (std::size_t p = 0; p < count; ++p) d[k][p] = side_length(b.x[i][p] - b.x[j][p], b.y[i][p] - b.y[j][p], b.z[i][p] - b.z[j][p]);
  }
  // The worst of its two triangles, as choose_among_all takes it (the first, then the
  // second if smaller).
  const auto& s0 = sides.triangle_sides[index.uses[0][0]];
  const auto& s1 = sides.triangle_sides[index.uses[0][1]];
  float w[Capacity];
  _Pragma("omp simd")
  for (std::size_t p = 0; p < count; ++p) {
    const float q0 = radius_ratio_from_sides_f(d[s0[0]][p], d[s0[1]][p], d[s0[2]][p]);
    const float q1 = radius_ratio_from_sides_f(d[s1[0]][p], d[s1[1]][p], d[s1[2]][p]);
    w[p] = q1 < q0 ? q1 : q0;
  }
  std::uint32_t miss[Capacity];
  std::size_t misses = 0;
  for (std::size_t p = 0; p < count; ++p) {
    b.index[p] = 0;
    b.worst[p] = w[p];
    miss[misses] = std::uint32_t(p);
    misses += (b.legal[p] & 1) == 0 || !(w[p] >= kGoodTriangulation);
  }
  if (misses == 0) return;
  PolygonBatch<Capacity> rest;
  rest.n = b.n;
  rest.count = misses;
  for (std::size_t m = 0; m < misses; ++m) {
    const std::size_t p = miss[m];
    for (int c = 0; c < b.n; ++c) rest.x[c][m] = b.x[c][p], rest.y[c][m] = b.y[c][p], rest.z[c][m] = b.z[c][p];
    rest.legal[m] = b.legal[p];
  }
  choose_among_all(rest);
  for (std::size_t m = 0; m < misses; ++m) b.index[miss[m]] = rest.index[m], b.worst[miss[m]] = rest.worst[m];
}

struct TriangulationChoice {
  std::size_t index = 0;  // into polygon_triangulations(polygon.size)
  float worst = 1.0f;     // its worst radius ratio (1 for a polygon of three corners: no choice is made)
};

// The rule for one polygon with corners p[0 .. polygon.size) in boundary order (a batch
// of one). A triangle has no choice: index 0, worst left at 1 so that triangles cost
// nothing (callers wanting its quality measure it themselves).
inline TriangulationChoice best_triangulation(const CaseTable::Polygon& polygon, const Point3d* p) {
  TriangulationChoice best;
  if (polygon.size <= 3) return best;
  PolygonBatch<1> b;
  b.n = polygon.size;
  b.count = 1;
  for (int c = 0; c < polygon.size; ++c) b.x[c][0] = float(p[c][0]), b.y[c][0] = float(p[c][1]), b.z[c][0] = float(p[c][2]);
  b.legal[0] = polygon.legal;
  choose_triangulations(b);
  best.index = b.index[0];
  best.worst = b.worst[0];
  return best;
}

}  // namespace eg
