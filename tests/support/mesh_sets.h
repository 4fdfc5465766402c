// Meshes compared as sets: vertices by their exact bits, triangles by their vertices'
// bits (rotated, orientation kept) and face group. What "the same mesh up to vertex and
// triangle order" means in the tests of the out-of-core path.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <set>
#include <utility>

#include "edgegroups/edgegroups.h"

namespace eg::test {

// A vertex as its exact bits (position, then normal if any).
using VertexKey = std::array<std::uint32_t, 6>;
// A triangle as its three vertices' keys, rotated so the smallest comes first (the
// orientation is kept).
using TriangleKey = std::array<VertexKey, 3>;

inline VertexKey vertex_key(const Mesh& m, std::size_t v) {
  VertexKey k{};
  std::memcpy(k.data(), &m.positions[3 * v], 12);
  if (!m.normals.empty()) std::memcpy(k.data() + 3, &m.normals[3 * v], 12);
  return k;
}

inline std::multiset<VertexKey> vertex_set(const Mesh& m) {
  std::multiset<VertexKey> s;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) s.insert(vertex_key(m, v));
  return s;
}

inline std::multiset<std::pair<TriangleKey, int>> triangle_set(const Mesh& m) {
  std::multiset<std::pair<TriangleKey, int>> s;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    TriangleKey k{vertex_key(m, m.triangles[3 * t]), vertex_key(m, m.triangles[3 * t + 1]),
                  vertex_key(m, m.triangles[3 * t + 2])};
    const auto first = std::min_element(k.begin(), k.end()) - k.begin();
    std::rotate(k.begin(), k.begin() + first, k.end());
    s.insert({k, m.face_groups.empty() ? -1 : m.face_groups[t]});
  }
  return s;
}

inline void expect_same_mesh_up_to_order(const Mesh& in_core, const Mesh& bricked) {
  ASSERT_EQ(in_core.vertex_count(), bricked.vertex_count());
  ASSERT_EQ(in_core.triangle_count(), bricked.triangle_count());
  EXPECT_TRUE(vertex_set(in_core) == vertex_set(bricked));
  EXPECT_TRUE(triangle_set(in_core) == triangle_set(bricked));
}

}  // namespace eg::test
