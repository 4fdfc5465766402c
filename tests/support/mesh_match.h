// Comparing a mesh with its copy read back from a quantizing format (Draco, .drc or
// .glb), which renumbers vertices and triangles. Header-only: used by
// tests/test_draco.cpp and tests/test_gltf.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"

namespace eg::test {

// Half a quantization step: Draco quantizes all axes in one cube whose side is the
// largest extent of the positions, into 2^bits - 1 steps.
inline double half_step(const Mesh& m, int bits) {
  double extent = 0;
  for (int k = 0; k < 3; ++k) {
    float lo = m.positions[k], hi = m.positions[k];
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
      lo = std::min(lo, m.positions[3 * v + k]);
      hi = std::max(hi, m.positions[3 * v + k]);
    }
    extent = std::max(extent, double(hi) - lo);
  }
  return 0.5 * extent / ((1 << bits) - 1);
}

// For each position of `decoded`, the vertex of `original` within `tolerance` per axis
// (-1 if none or several): Draco's Edgebreaker renumbers vertices. Vertices of an
// extracted mesh are far apart compared to the tolerance, so a match is unique.
inline std::vector<std::int64_t> match_vertices(const Mesh& original, const Buffer<float>& decoded, double tolerance) {
  const double cell = 4 * tolerance;
  auto key = [&](const float* p, int dx, int dy, int dz) {
    const auto c = [&](int k, int d) { return static_cast<std::int64_t>(std::floor(p[k] / cell)) + d; };
    return (c(0, dx) * 73856093) ^ (c(1, dy) * 19349663) ^ (c(2, dz) * 83492791);
  };
  std::unordered_multimap<std::int64_t, std::size_t> grid;
  for (std::size_t v = 0; v < original.vertex_count(); ++v) grid.emplace(key(&original.positions[3 * v], 0, 0, 0), v);
  std::vector<std::int64_t> match(decoded.size() / 3, -1);
  for (std::size_t d = 0; d < match.size(); ++d) {
    const float* p = &decoded[3 * d];
    int found = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto range = grid.equal_range(key(p, dx, dy, dz));
          for (auto it = range.first; it != range.second; ++it) {
            const float* q = &original.positions[3 * it->second];
            if (std::abs(p[0] - q[0]) <= tolerance && std::abs(p[1] - q[1]) <= tolerance &&
                std::abs(p[2] - q[2]) <= tolerance) {
              match[d] = found++ ? -2 : static_cast<std::int64_t>(it->second);
            }
          }
        }
    if (match[d] == -2) match[d] = -1;
  }
  return match;
}

// A triangle as its corners rotated to start at the smallest id (orientation kept).
inline std::array<std::int64_t, 3> canonical(std::int64_t a, std::int64_t b, std::int64_t c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

// Expects `decoded` to be `original` up to renumbering and quantization: every vertex
// matches one original vertex within `tolerance`, one to one, and every triangle (with
// its orientation and face group) is an original triangle.
inline void expect_same_up_to_quantization(const Mesh& original, const Mesh& decoded, double tolerance) {
  ASSERT_EQ(decoded.vertex_count(), original.vertex_count());
  ASSERT_EQ(decoded.triangle_count(), original.triangle_count());
  const std::vector<std::int64_t> match = match_vertices(original, decoded.positions, tolerance);
  std::vector<int> used(original.vertex_count(), 0);
  for (std::int64_t m : match) {
    ASSERT_GE(m, 0) << "a decoded vertex is not within " << tolerance << " of exactly one original vertex";
    ++used[m];
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), static_cast<std::ptrdiff_t>(used.size()));

  std::map<std::array<std::int64_t, 3>, int> group_of;
  for (std::size_t f = 0; f < original.triangle_count(); ++f) {
    const std::uint32_t* t = &original.triangles[3 * f];
    group_of[canonical(t[0], t[1], t[2])] = original.face_groups.empty() ? -1 : original.face_groups[f];
  }
  std::size_t missing = 0, wrong_group = 0;
  for (std::size_t f = 0; f < decoded.triangle_count(); ++f) {
    const std::uint32_t* t = &decoded.triangles[3 * f];
    const auto it = group_of.find(canonical(match[t[0]], match[t[1]], match[t[2]]));
    if (it == group_of.end()) {
      ++missing;
      continue;
    }
    const int group = decoded.face_groups.empty() ? -1 : decoded.face_groups[f];
    wrong_group += group != it->second;
  }
  EXPECT_EQ(missing, 0u);
  EXPECT_EQ(wrong_group, 0u);
  if (!original.normals.empty()) {
    ASSERT_EQ(decoded.normals.size(), decoded.positions.size());
    double worst = 0;
    for (std::size_t d = 0; d < match.size(); ++d) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += double(decoded.normals[3 * d + k]) * original.normals[3 * match[d] + k];
      worst = std::max(worst, std::acos(std::min(1.0, dot)));
    }
    EXPECT_LT(worst, 0.01);  // radians: 10-bit octahedral normals
  }
  if (!original.values.empty()) {  // values are never quantized
    ASSERT_EQ(decoded.values.size(), decoded.vertex_count());
    std::size_t wrong = 0;
    for (std::size_t d = 0; d < match.size(); ++d) wrong += decoded.values[d] != original.values[std::size_t(match[d])];
    EXPECT_EQ(wrong, 0u);
  }
}

}  // namespace eg::test
