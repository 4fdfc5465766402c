#include "engine/tet_lattice.h"

#include <algorithm>
#include <utility>

#include "engine/tet_groups.h"
#include "engine/vec3.h"

namespace eg::tet {
namespace {

using Vec = Vec3;
using vec::cross;
using vec::dot;
using vec::sub;
Vec position(const PointRef& p) {
  return {p.d[0] + 0.5 * p.kind, p.d[1] + 0.5 * p.kind, p.d[2] + 0.5 * p.kind};
}

int group_of(Cell cell, std::array<int, 3> edges) {
  std::sort(edges.begin(), edges.end());
  const auto& groups = tet::edge_groups(cell);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const EdgeTriple& t : groups[g].triples)
      if (t == edges) return int(g);
  throw Error(ErrorCode::Internal, "a Marching Tetrahedra triangle in no edge group");
}

// The triangles of the 14 sign cases with a surface, wound so that their normal points
// from the above vertices toward the below ones (the winding does not depend on where
// the cut points lie inside their edges, so the edge midpoints decide it).
void build_cases(Cell cell, LatticeTet& t) {
  Vec p[4];
  for (int i = 0; i < 4; ++i) p[i] = position(t.v[i]);
  const auto mid = [&](int e) {
    const auto& ev = tet::kEdgeVertices[e];
    return Vec{(p[ev[0]][0] + p[ev[1]][0]) / 2, (p[ev[0]][1] + p[ev[1]][1]) / 2, (p[ev[0]][2] + p[ev[1]][2]) / 2};
  };
  for (int mask = 0; mask < 16; ++mask) {
    TetCase& c = t.cases[mask];
    if (mask == 0 || mask == 15) continue;
    Vec below{0, 0, 0}, above{0, 0, 0};
    int nb = 0, na = 0;
    for (int i = 0; i < 4; ++i) {
      Vec& acc = (mask >> i & 1) ? below : above;
      ((mask >> i & 1) ? nb : na) += 1;
      for (int a = 0; a < 3; ++a) acc[a] += p[i][a];
    }
    Vec toward{};
    for (int a = 0; a < 3; ++a) toward[a] = below[a] / nb - above[a] / na;
    const auto oriented = [&](int e0, int e1, int e2) {
      TetTriangle tri;
      tri.edges = {std::int8_t(e0), std::int8_t(e1), std::int8_t(e2)};
      const Vec n = cross(sub(mid(e1), mid(e0)), sub(mid(e2), mid(e0)));
      const double s = dot(n, toward);
      if (s == 0) throw Error(ErrorCode::Internal, "a flat Marching Tetrahedra triangle");
      if (s < 0) std::swap(tri.edges[1], tri.edges[2]);
      tri.group = std::uint8_t(group_of(cell, {e0, e1, e2}));
      return tri;
    };
    std::vector<int> in, out;
    for (int i = 0; i < 4; ++i) ((mask >> i & 1) ? in : out).push_back(i);
    if (in.size() != 2) {  // a star: the lone vertex's three edges
      const int lone = in.size() == 1 ? in[0] : out[0];
      std::array<int, 3> e{};
      int n = 0;
      for (int j = 0; j < 4; ++j)
        if (j != lone) e[n++] = tet::edge_between(lone, j);
      c.count = 1;
      c.tri[0][0] = oriented(e[0], e[1], e[2]);
      continue;
    }
    // 2-2 split {a, b} | {c, d}: the quad of the cut points on a-c, c-b, b-d, d-a.
    const int a = in[0], b = in[1], cc = out[0], d = out[1];
    const int q[4] = {tet::edge_between(a, cc), tet::edge_between(cc, b), tet::edge_between(b, d),
                      tet::edge_between(d, a)};
    c.count = 2;
    for (int diag = 0; diag < 2; ++diag) {  // the diagonal q[diag] - q[diag + 2]
      const int p0 = q[diag], p1 = q[diag + 1], p2 = q[diag + 2], p3 = q[(diag + 3) % 4];
      c.tri[diag][0] = oriented(p0, p1, p2);
      c.tri[diag][1] = oriented(p2, p3, p0);
    }
  }
}

TetLattice build_lattice(Cell cell, std::vector<EdgeType> edges, std::vector<std::array<PointRef, 4>> tets,
                      bool centres) {
  TetLattice l;
  l.cell = cell;
  l.centres = centres;
  l.edges = std::move(edges);
  l.occurrences.resize(l.edges.size());
  const auto sub_offset = [](const Offset& a, const Offset& b) { return Offset{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
  for (const auto& points : tets) {
    LatticeTet t;
    t.v = points;
    for (int a = 0; a < 3; ++a) {
      t.lim[a] = 0;
      for (const PointRef& p : points) t.lim[a] = std::max(t.lim[a], p.d[a] + p.kind);
    }
    const int index = int(l.tets.size());
    for (int e = 0; e < 6; ++e) {
      const PointRef& pi = points[tet::kEdgeVertices[e][0]];
      const PointRef& pj = points[tet::kEdgeVertices[e][1]];
      int found = -1;
      Offset anchor{};
      for (int k = 0; k < int(l.edges.size()); ++k) {
        const EdgeType& et = l.edges[k];
        for (int dir = 0; dir < 2; ++dir) {
          const PointRef& from = dir ? pj : pi;
          const PointRef& to = dir ? pi : pj;
          if (et.from_kind == from.kind && et.to.kind == to.kind && et.to.d == sub_offset(to.d, from.d)) {
            if (found >= 0) throw Error(ErrorCode::Internal, "a tetrahedron edge matches two lattice edges");
            found = k;
            anchor = from.d;
          }
        }
      }
      if (found < 0) throw Error(ErrorCode::Internal, "a tetrahedron edge is no lattice edge");
      t.edge[e].type = found;
      t.edge[e].anchor = anchor;
      l.occurrences[found].push_back({index, Offset{-anchor[0], -anchor[1], -anchor[2]}});
      // Rank arrays: the edges of this type anchored in row (dy, dz) of the cell row.
      int key = -1;
      for (int k = 0; k < int(l.rank_keys.size()); ++k)
        if (l.rank_keys[k].type == found && l.rank_keys[k].dy == anchor[1] && l.rank_keys[k].dz == anchor[2]) key = k;
      if (key < 0) {
        key = int(l.rank_keys.size());
        l.rank_keys.push_back({found, anchor[1], anchor[2]});
      }
      t.edge[e].rank_key = key;
    }
    for (const PointRef& p : points)
      if (std::find(l.cell_points.begin(), l.cell_points.end(), p) == l.cell_points.end()) l.cell_points.push_back(p);
    build_cases(cell, t);
    l.tets.push_back(t);
  }
  // State rows needed by a row's work: tetrahedron points, the edges anchored in the row,
  // and the edges the rank arrays count (anchored in rows dy, dz of the cell row).
  const auto need = [&](int kind, int dy, int dz) {
    if (dy > 1 || dz > 1 || dy < 0 || dz < 0) throw Error(ErrorCode::Internal, "a lattice reaching past the next row");
    l.rows[kind][dy][dz] = true;
  };
  for (const PointRef& p : l.cell_points) need(p.kind, p.d[1], p.d[2]);
  for (const EdgeType& e : l.edges) {
    need(e.from_kind, 0, 0);
    need(e.to.kind, e.to.d[1], e.to.d[2]);
  }
  for (const RankKey& k : l.rank_keys) {
    const EdgeType& e = l.edges[k.type];
    need(e.from_kind, k.dy, k.dz);
    need(e.to.kind, k.dy + e.to.d[1], k.dz + e.to.d[2]);
  }
  for (const PointRef& p : l.cell_points)
    for (int a = 0; a < 3; ++a) l.reach = std::max(l.reach, p.d[a] + p.kind);
  for (const EdgeType& e : l.edges)
    for (int a = 0; a < 3; ++a) l.reach = std::max({l.reach, e.from_kind, e.to.d[a] + e.to.kind});
  return l;
}

PointRef grid(int x, int y, int z) { return {0, {x, y, z}}; }
PointRef centre(int x, int y, int z) { return {1, {x, y, z}}; }

const TetLattice& kuhn_lattice() {
  static const TetLattice l = [] {
    std::vector<EdgeType> edges;
    for (const Offset& d : {Offset{1, 0, 0}, Offset{0, 1, 0}, Offset{0, 0, 1}, Offset{1, 1, 0}, Offset{1, 0, 1},
                            Offset{0, 1, 1}, Offset{1, 1, 1}})
      edges.push_back({0, {0, d}});
    std::vector<std::array<PointRef, 4>> tets;
    std::array<int, 3> axes = {0, 1, 2};
    do {  // the path (0,0,0) -> +axes[0] -> +axes[1] -> +axes[2]
      std::array<PointRef, 4> t;
      Offset p{0, 0, 0};
      t[0] = {0, p};
      for (int k = 0; k < 3; ++k) {
        p[axes[k]] = 1;
        t[k + 1] = {0, p};
      }
      tets.push_back(t);
    } while (std::next_permutation(axes.begin(), axes.end()));
    return build_lattice(Cell::Kuhn, edges, tets, false);
  }();
  return l;
}

const TetLattice& bcc_lattice() {
  static const TetLattice l = [] {
    std::vector<EdgeType> edges;
    for (int a = 0; a < 3; ++a) {
      Offset d{0, 0, 0};
      d[a] = 1;
      edges.push_back({0, {0, d}});
    }
    for (int o = 0; o < 8; ++o) edges.push_back({1, grid(o & 1, o >> 1 & 1, o >> 2 & 1)});
    for (int a = 0; a < 3; ++a) {
      Offset d{0, 0, 0};
      d[a] = 1;
      edges.push_back({1, {1, d}});
    }
    // The face between cell (0,0,0) and its +a neighbour: its 4 edges (u, the edge's axis;
    // w, the third axis at 0 or 1), each with the two centres.
    std::vector<std::array<PointRef, 4>> tets;
    for (int a = 0; a < 3; ++a)
      for (int u = 0; u < 3; ++u) {
        if (u == a) continue;
        const int w = 3 - a - u;
        for (int s = 0; s < 2; ++s) {
          Offset p0{0, 0, 0};
          p0[a] = 1;
          p0[w] = s;
          Offset p1 = p0;
          p1[u] = 1;
          Offset c1{0, 0, 0};
          c1[a] = 1;
          tets.push_back({PointRef{0, p0}, PointRef{0, p1}, centre(0, 0, 0), PointRef{1, c1}});
        }
      }
    return build_lattice(Cell::Bcc, edges, tets, true);
  }();
  return l;
}

}  // namespace

const TetLattice& lattice(Cell cell) { return cell == Cell::Bcc ? bcc_lattice() : kuhn_lattice(); }

}  // namespace eg::tet
