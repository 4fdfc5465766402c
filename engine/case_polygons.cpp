#include "engine/case_polygons.h"

#include <algorithm>
#include <map>
#include <string>

#include "edgegroups/edgegroups.h"
#include "engine/cube.h"

namespace eg {

std::vector<CasePolygon> case_polygons(const CaseTable& table, int c) {
  auto fail = [c](const char* why) -> void {
    throw Error(ErrorCode::Internal, "case " + std::to_string(c) + ": " + why);
  };
  // Directed sides of the triangles; a side whose reverse is also there is a diagonal.
  std::map<std::pair<int, int>, int> sides;
  for (int t = 0; t < table.triangle_count[c]; ++t)
    for (int k = 0; k < 3; ++k) ++sides[{table.triangles[c][3 * t + k], table.triangles[c][3 * t + (k + 1) % 3]}];
  std::array<int, 12> next;
  next.fill(-1);
  for (const auto& [side, n] : sides) {
    if (n != 1) fail("a side is used twice in one direction");
    if (sides.count({side.second, side.first})) continue;
    if (next[side.first] != -1) fail("an edge starts two boundary sides");
    next[side.first] = side.second;
  }
  std::vector<CasePolygon> polygons;
  std::array<bool, 12> seen{};
  for (int start = 0; start < 12; ++start) {
    if (next[start] == -1 || seen[start]) continue;
    CasePolygon p;
    for (int e = start; !seen[e]; e = next[e]) {
      if (p.size == kMaxPolygonSize || next[e] == -1) fail("a boundary cycle is open or too long");
      seen[e] = true;
      p.edges[p.size++] = e;
    }
    polygons.push_back(p);
  }
  int triangles = 0;
  for (const auto& p : polygons) triangles += p.size - 2;
  if (triangles != table.triangle_count[c]) fail("the triangles are not a triangulation of their boundary cycles");
  return polygons;
}

namespace {
// Triangulations of the chain of corners i..j closed by the side (i, j).
std::vector<Triangulation> triangulate(int i, int j) {
  if (j - i < 2) return {Triangulation{}};
  std::vector<Triangulation> out;
  for (int k = i + 1; k < j; ++k)
    for (const auto& left : triangulate(i, k))
      for (const auto& right : triangulate(k, j)) {
        Triangulation t{LocalTriangle{std::uint8_t(i), std::uint8_t(k), std::uint8_t(j)}};
        t.insert(t.end(), left.begin(), left.end());
        t.insert(t.end(), right.begin(), right.end());
        out.push_back(t);
      }
  return out;
}
}  // namespace

const std::vector<Triangulation>& polygon_triangulations(int n) {
  static const std::array<std::vector<Triangulation>, kMaxPolygonSize + 1> all = [] {
    std::array<std::vector<Triangulation>, kMaxPolygonSize + 1> a;
    for (int m = 3; m <= kMaxPolygonSize; ++m) a[m] = triangulate(0, m - 1);
    return a;
  }();
  if (n < 3 || n > kMaxPolygonSize) throw Error(ErrorCode::InvalidArgument, "polygon size out of range");
  return all[n];
}

const TriangulationIndex& triangulation_index(int n) {
  static const std::array<TriangulationIndex, kMaxPolygonSize + 1> all = [] {
    std::array<TriangulationIndex, kMaxPolygonSize + 1> a;
    for (int m = 3; m <= kMaxPolygonSize; ++m)
      for (const Triangulation& t : polygon_triangulations(m)) {
        std::array<std::uint8_t, 5> uses{};
        std::array<std::uint8_t, 15> corners{};
        for (std::size_t i = 0; i < t.size(); ++i) {
          for (std::size_t j = 0; j < 3; ++j) corners[3 * i + j] = t[i][j];
          auto& list = a[std::size_t(m)].triangles;
          const auto it = std::find(list.begin(), list.end(), t[i]);
          uses[i] = std::uint8_t(it - list.begin());
          if (it == list.end()) list.push_back(t[i]);
        }
        a[std::size_t(m)].uses.push_back(uses);
        a[std::size_t(m)].corners.push_back(corners);
      }
    return a;
  }();
  if (n < 3 || n > kMaxPolygonSize) throw Error(ErrorCode::InvalidArgument, "polygon size out of range");
  return all[std::size_t(n)];
}

bool is_face_triangle(int e0, int e1, int e2) {
  const std::uint16_t tri = std::uint16_t((1u << e0) | (1u << e1) | (1u << e2));
  for (int f = 0; f < 6; ++f)
    if ((tri & cube::face_edges(f)) == tri) return true;
  return false;
}

bool share_a_face(int e0, int e1) {
  if (e0 == e1) return false;
  const std::uint16_t pair = std::uint16_t((1u << e0) | (1u << e1));
  for (int f = 0; f < 6; ++f)
    if ((pair & cube::face_edges(f)) == pair) return true;
  return false;
}

bool is_legal(const CasePolygon& p, const Triangulation& t) {
  auto is_diagonal = [&](int i, int j) { return (i + 1) % p.size != j && (j + 1) % p.size != i; };
  return std::none_of(t.begin(), t.end(), [&](const LocalTriangle& tri) {
    for (int k = 0; k < 3; ++k) {
      const int i = tri[k], j = tri[(k + 1) % 3];
      if (is_diagonal(i, j) && share_a_face(p.edges[i], p.edges[j])) return true;
    }
    return false;
  });
}

}  // namespace eg
