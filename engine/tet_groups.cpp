#include "engine/tet_groups.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include "edgegroups/edgegroups.h"
#include "engine/vec3.h"

namespace eg::tet {

namespace {

using Vec = Vec3;
using vec::det3;
using vec::distance;
using vec::dot;
using vec::sub;

double signed_volume6(const Tetrahedron& t) {
  return det3(sub(t[1], t[0]), sub(t[2], t[0]), sub(t[3], t[0]));
}

EdgeTriple sorted(EdgeTriple t) {
  std::sort(t.begin(), t.end());
  return t;
}

// Completes a vertex permutation with its edge action and orientation.
Symmetry make_symmetry(const Tetrahedron& tet, const std::array<int, 4>& p) {
  Symmetry s;
  s.vertex = p;
  for (int e = 0; e < 6; ++e) s.edge[e] = edge_between(p[kEdgeVertices[e][0]], p[kEdgeVertices[e][1]]);
  const Tetrahedron image = {tet[p[0]], tet[p[1]], tet[p[2]], tet[p[3]]};
  s.determinant = signed_volume6(image) * signed_volume6(tet) > 0 ? 1 : -1;
  return s;
}

void check_solid(const Tetrahedron& tet) {
  double scale = 0.0;
  for (double l : edge_lengths(tet)) scale = std::max(scale, l);
  if (!(std::abs(signed_volume6(tet)) > 1e-9 * scale * scale * scale))
    throw Error(ErrorCode::InvalidArgument, "the tetrahedron is flat");
}

bool is_lattice_vector(const Vec& v, Lattice lattice) {
  // Z^3, or for BCC Z^3 u (Z^3 + (1/2, 1/2, 1/2)): 2v integral with all parities equal.
  std::array<long, 3> twice{};
  for (int k = 0; k < 3; ++k) {
    const double x = 2.0 * v[k];
    twice[k] = std::lround(x);
    if (std::abs(x - twice[k]) > 1e-9) return false;
  }
  const bool all_even = twice[0] % 2 == 0 && twice[1] % 2 == 0 && twice[2] % 2 == 0;
  const bool all_odd = twice[0] % 2 != 0 && twice[1] % 2 != 0 && twice[2] % 2 != 0;
  return lattice == Lattice::Cubic ? all_even : (all_even || all_odd);
}

std::vector<MtTriple> build_mt_triples() {
  std::set<EdgeTriple> stars, quads;
  for (int mask = 1; mask < 15; ++mask) {  // bit v: vertex v below the isovalue
    const auto inside = [&](int v) { return ((mask >> v) & 1) != 0; };
    std::vector<int> active;
    for (int e = 0; e < 6; ++e)
      if (inside(kEdgeVertices[e][0]) != inside(kEdgeVertices[e][1])) active.push_back(e);
    if (active.size() == 3) {
      stars.insert({active[0], active[1], active[2]});
      continue;
    }
    if (active.size() != 4) throw Error(ErrorCode::Internal, "a tetrahedron case with neither 3 nor 4 active edges");
    // 2-2 split {a, b} | {c, d}: the cut points on a-c, c-b, b-d, d-a form the quad.
    std::vector<int> in, out;
    for (int v = 0; v < 4; ++v) (inside(v) ? in : out).push_back(v);
    const int a = in[0], b = in[1], c = out[0], d = out[1];
    const std::array<int, 4> cycle = {edge_between(a, c), edge_between(c, b), edge_between(b, d), edge_between(d, a)};
    for (int diagonal = 0; diagonal < 2; ++diagonal) {  // the diagonal from cycle[diagonal] to cycle[diagonal + 2]
      const int p = cycle[diagonal], q = cycle[diagonal + 1], r = cycle[diagonal + 2], s = cycle[(diagonal + 3) % 4];
      quads.insert(sorted({p, q, r}));  // triangles (p, q, r) and (r, s, p)
      quads.insert(sorted({r, s, p}));
    }
  }
  std::vector<MtTriple> out;
  for (const auto& t : stars) out.push_back({t, TripleKind::Star});
  for (const auto& t : quads) {
    if (stars.count(t)) throw Error(ErrorCode::Internal, "a triple is both a star and a quad triple");
    out.push_back({t, TripleKind::Quad});
  }
  std::sort(out.begin(), out.end(), [](const MtTriple& x, const MtTriple& y) { return x.edges < y.edges; });
  return out;
}

// "1", "√2", "√3/2": the length as sqrt(k)/2 when 4 l^2 is an integer k.
std::string length_text(double l) {
  const double k4 = 4.0 * l * l;
  const long k = std::lround(k4);
  char buf[64];
  if (std::abs(k4 - k) < 1e-9 && k > 0) {
    const auto root = [](long n) {
      const long r = std::lround(std::sqrt(double(n)));
      return r * r == n ? r : -1;
    };
    if (k % 4 == 0) {
      const long m = k / 4, r = root(m);
      if (r > 0) return std::to_string(r);
      return "√" + std::to_string(m);
    }
    const long r = root(k);
    if (r > 0) return std::to_string(r) + "/2";
    return "√" + std::to_string(k) + "/2";
  }
  std::snprintf(buf, sizeof buf, "%.4f", l);
  return buf;
}

std::string angle_text(const Vec& centre, const Vec& a, const Vec& b) {
  const Vec u = sub(a, centre), v = sub(b, centre);
  const double c = std::clamp(dot(u, v) / std::sqrt(dot(u, u) * dot(v, v)), -1.0, 1.0);
  const double degrees = std::acos(c) * 180.0 / 3.14159265358979323846;
  char buf[32];
  if (std::abs(degrees - std::round(degrees)) < 1e-6) std::snprintf(buf, sizeof buf, "%.0f°", degrees);
  else std::snprintf(buf, sizeof buf, "%.1f°", degrees);
  return buf;
}

void check_group(Cell cell, int group) {
  const int n = static_cast<int>(edge_groups(cell).size());
  if (group < 0 || group >= n)
    throw Error(ErrorCode::InvalidArgument, std::string(cell_name(cell)) + " edge group " + std::to_string(group) +
                                                " is not in 0.." + std::to_string(n - 1));
}

TriangleFamilyFn group_family(Cell cell, int group) {
  check_group(cell, group);
  const Tetrahedron& tet = tetrahedron(cell);
  const EdgeTriple& rep = edge_groups(cell)[group].triples.front();
  std::array<Point3d, 3> start, end;
  for (int i = 0; i < 3; ++i) {
    start[i] = tet[kEdgeVertices[rep[i]][0]];
    end[i] = tet[kEdgeVertices[rep[i]][1]];
  }
  return cut_point_family(start, end);
}

}  // namespace

const Tetrahedron& tetrahedron(Cell cell) noexcept {
  static const Tetrahedron bcc = {{{0, 0, 0}, {1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}}};
  static const Tetrahedron kuhn = {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}}};
  return cell == Cell::Bcc ? bcc : kuhn;
}

Lattice lattice_of(Cell cell) noexcept { return cell == Cell::Bcc ? Lattice::BodyCentredCubic : Lattice::Cubic; }

int edge_between(int a, int b) noexcept {
  for (int e = 0; e < 6; ++e)
    if ((kEdgeVertices[e][0] == a && kEdgeVertices[e][1] == b) || (kEdgeVertices[e][0] == b && kEdgeVertices[e][1] == a))
      return e;
  return -1;
}

std::array<double, 6> edge_lengths(const Tetrahedron& tet) {
  std::array<double, 6> out{};
  for (int e = 0; e < 6; ++e) out[e] = distance(tet[kEdgeVertices[e][0]], tet[kEdgeVertices[e][1]]);
  return out;
}

std::vector<Symmetry> isometries(const Tetrahedron& tet) {
  check_solid(tet);
  const std::array<double, 6> length = edge_lengths(tet);
  std::vector<Symmetry> out;
  std::array<int, 4> p = {0, 1, 2, 3};  // lexicographic: the identity first
  do {
    bool keeps = true;
    for (int e = 0; e < 6 && keeps; ++e) {
      const double image = distance(tet[p[kEdgeVertices[e][0]]], tet[p[kEdgeVertices[e][1]]]);
      keeps = std::abs(image - length[e]) <= 1e-9 * length[e];
    }
    if (keeps) out.push_back(make_symmetry(tet, p));
  } while (std::next_permutation(p.begin(), p.end()));
  return out;
}

std::vector<Symmetry> lattice_stabilizer(const Tetrahedron& tet, Lattice lattice) {
  check_solid(tet);
  Vec c{};
  for (const auto& v : tet)
    for (int k = 0; k < 3; ++k) c[k] += v[k] / 4.0;
  double scale = 0.0;
  for (double l : edge_lengths(tet)) scale = std::max(scale, l);
  std::vector<Symmetry> out;
  std::array<int, 3> axis = {0, 1, 2};
  do {
    for (int flips = 0; flips < 8; ++flips) {
      // (A u)[k] = sign[k] u[axis[k]]
      const std::array<double, 3> sign = {(flips & 1) ? -1.0 : 1.0, (flips & 2) ? -1.0 : 1.0, (flips & 4) ? -1.0 : 1.0};
      const auto apply = [&](const Vec& u) { return Vec{sign[0] * u[axis[0]], sign[1] * u[axis[1]], sign[2] * u[axis[2]]}; };
      if (!is_lattice_vector(sub(c, apply(c)), lattice)) continue;
      std::array<int, 4> p{};
      bool permutes = true;
      for (int i = 0; i < 4 && permutes; ++i) {
        const Vec moved = apply(sub(tet[i], c));
        const Vec image = {moved[0] + c[0], moved[1] + c[1], moved[2] + c[2]};
        p[i] = -1;
        for (int j = 0; j < 4; ++j)
          if (distance(image, tet[j]) <= 1e-9 * scale) p[i] = j;
        permutes = p[i] >= 0;
      }
      if (permutes) out.push_back(make_symmetry(tet, p));
    }
  } while (std::next_permutation(axis.begin(), axis.end()));
  std::sort(out.begin(), out.end(), [](const Symmetry& x, const Symmetry& y) { return x.vertex < y.vertex; });
  return out;
}

const std::vector<MtTriple>& mt_triples() {
  static const std::vector<MtTriple> all = build_mt_triples();
  return all;
}

std::vector<TetOrbit> triple_orbits(const std::vector<Symmetry>& group) {
  const auto& all = mt_triples();
  std::vector<bool> seen(all.size(), false);
  std::vector<TetOrbit> orbits;
  const auto index_of = [&](const EdgeTriple& t) {
    for (std::size_t i = 0; i < all.size(); ++i)
      if (all[i].edges == t) return i;
    throw Error(ErrorCode::Internal, "an isometry maps a Marching Tetrahedra triple to a non-triple");
  };
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (seen[i]) continue;
    TetOrbit orbit{all[i].kind, {}};
    for (const auto& s : group) {
      const EdgeTriple& t = all[i].edges;
      const std::size_t at = index_of(sorted({s.edge[t[0]], s.edge[t[1]], s.edge[t[2]]}));
      if (all[at].kind != orbit.kind) throw Error(ErrorCode::Internal, "an isometry maps a star to a quad triple");
      if (!seen[at]) {
        seen[at] = true;
        orbit.triples.push_back(all[at].edges);
      }
    }
    std::sort(orbit.triples.begin(), orbit.triples.end());
    orbits.push_back(std::move(orbit));
  }
  std::stable_sort(orbits.begin(), orbits.end(), [](const TetOrbit& x, const TetOrbit& y) {
    if (x.kind != y.kind) return x.kind == TripleKind::Star;
    return x.triples.front() < y.triples.front();
  });
  return orbits;
}

const std::vector<TetOrbit>& edge_groups(Cell cell) {
  static const std::vector<TetOrbit> bcc = triple_orbits(isometries(tetrahedron(Cell::Bcc)));
  static const std::vector<TetOrbit> kuhn = triple_orbits(isometries(tetrahedron(Cell::Kuhn)));
  return cell == Cell::Bcc ? bcc : kuhn;
}

std::array<int, 4> triple_vertices(const EdgeTriple& edges, TripleKind kind) {
  std::array<int, 4> degree{};
  for (int e : edges)
    for (int v : kEdgeVertices[e]) ++degree[v];
  if (kind == TripleKind::Star) {
    const int centre = static_cast<int>(std::find(degree.begin(), degree.end(), 3) - degree.begin());
    if (centre == 4) throw Error(ErrorCode::InvalidArgument, "not a star: no vertex is on all three edges");
    std::array<int, 4> out = {centre, 0, 0, 0};
    int n = 1;
    for (int v = 0; v < 4; ++v)
      if (v != centre) out[n++] = v;
    return out;
  }
  // A path: two ends of degree 1; walk from the lower one.
  std::vector<int> ends;
  for (int v = 0; v < 4; ++v)
    if (degree[v] == 1) ends.push_back(v);
  if (ends.size() != 2) throw Error(ErrorCode::InvalidArgument, "not a path of three edges");
  std::array<int, 4> out = {ends[0], -1, -1, -1};
  std::array<bool, 3> used{};
  for (int n = 1; n < 4; ++n)
    for (int i = 0; i < 3; ++i) {
      const auto& ev = kEdgeVertices[edges[i]];
      if (used[i] || (ev[0] != out[n - 1] && ev[1] != out[n - 1])) continue;
      used[i] = true;
      out[n] = ev[0] == out[n - 1] ? ev[1] : ev[0];
      break;
    }
  if (out[3] != ends[1]) throw Error(ErrorCode::InvalidArgument, "not a path of three edges");
  return out;
}

std::string describe(Cell cell, const EdgeTriple& edges, TripleKind kind) {
  const Tetrahedron& tet = tetrahedron(cell);
  const std::array<int, 4> v = triple_vertices(edges, kind);
  const auto len = [&](int a, int b) { return length_text(distance(tet[a], tet[b])); };
  std::string out;
  if (kind == TripleKind::Star) {
    out = "star at " + std::to_string(v[0]) + ": " + len(v[0], v[1]) + ", " + len(v[0], v[2]) + ", " +
          len(v[0], v[3]) + " (angles " + angle_text(tet[v[0]], tet[v[1]], tet[v[2]]) + ", " +
          angle_text(tet[v[0]], tet[v[1]], tet[v[3]]) + ", " + angle_text(tet[v[0]], tet[v[2]], tet[v[3]]) + ")";
  } else {
    out = "path " + std::to_string(v[0]) + "-" + std::to_string(v[1]) + "-" + std::to_string(v[2]) + "-" +
          std::to_string(v[3]) + ": " + len(v[0], v[1]) + ", " + len(v[1], v[2]) + ", " + len(v[2], v[3]) +
          " (angles " + angle_text(tet[v[1]], tet[v[0]], tet[v[2]]) + ", " +
          angle_text(tet[v[2]], tet[v[1]], tet[v[3]]) + ")";
  }
  return out;
}

GroupStats tet_group_bounds(Cell cell, int group, int samples_per_axis, GroupExtrema* where) {
  GroupStats stats = triangle_family_bounds(group_family(cell, group), samples_per_axis, where);
  stats.group = group;
  return stats;
}

std::vector<GroupStats> tet_groups_bounds(Cell cell, int samples_per_axis) {
  std::vector<GroupStats> out;
  for (int g = 0; g < static_cast<int>(edge_groups(cell).size()); ++g)
    out.push_back(tet_group_bounds(cell, g, samples_per_axis));
  return out;
}

double tet_triangle_quality(Cell cell, int group, const std::array<double, 3>& t) {
  const auto tri = group_family(cell, group)(t);
  return radius_ratio((*tri)[0], (*tri)[1], (*tri)[2]);
}

}  // namespace eg::tet
