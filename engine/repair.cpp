#include "engine/repair.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "engine/case_polygons.h"
#include "engine/dynamic_triangulation.h"
#include "engine/edge_groups.h"
#include "engine/quality.h"
#include "engine/repair_cells.h"
#include "engine/vertex_placement.h"

namespace eg {

std::vector<CutPolicy> repair_candidate_policies(const CutPolicy& used) {
  const double gain = used.gain > 0 ? used.gain : 0.3;  // the paper's displacement
  auto policy = [&](double g, Macet macet, double strength, NormalEstimate normal, double target = 0.5) {
    CutPolicy p;
    p.target = target;
    p.gain = g;
    p.macet = macet;
    p.max_move = used.max_move;
    p.strength = strength;
    p.normal = normal;
    return p;
  };
  const auto central = NormalEstimate::CentralDifferences, edge = NormalEstimate::EdgeDerivative;
  return {
      policy(0.0, Macet::None, 1.0, central),          // the plain cut point
      policy(gain, Macet::None, 1.0, central),         // displaced
      policy(gain, Macet::Projection, 0.25, central),  // partial projections of the displaced point
      policy(gain, Macet::Projection, 0.5, central),
      policy(gain, Macet::Projection, 0.75, central),
      policy(gain, Macet::Projection, 1.0, central),
      policy(0.0, Macet::Projection, 0.5, central),    // projections of the plain point
      policy(0.0, Macet::Projection, 1.0, central),
      policy(gain, Macet::Projection, 0.5, edge),      // along the second normal estimate
      policy(gain, Macet::Projection, 1.0, edge),
      policy(gain, Macet::Projection, 0.5, central, 0.25),  // tangential slides: other points of the edge projected
      policy(gain, Macet::Projection, 0.5, central, 0.75),
      policy(gain, Macet::Projection, 1.0, central, 0.25),
      policy(gain, Macet::Projection, 1.0, central, 0.75),
      policy(gain, Macet::Projection, 1.0, central, 0.0),
      policy(gain, Macet::Projection, 1.0, central, 1.0),
      policy(gain, Macet::Projection, 0.5, central, 0.0),
      policy(gain, Macet::Projection, 0.5, central, 1.0),
  };
}

namespace {

using repair::RepairCell;

// The pass's colour classes: two edges of one axis whose lower samples have the same
// coordinate parities share no cell (they differ by at least 2 in some coordinate).
constexpr int kColours = 24;
int colour_of(const GridEdge& e) {
  return 8 * e.axis + int(e.p[0] & 1) + 2 * int(e.p[1] & 1) + 4 * int(e.p[2] & 1);
}

struct Candidate {
  float position[3];
  float normal[3];
};

// A vertex the current pass visits.
struct WorkVertex {
  std::uint64_t key = 0;
  std::uint32_t vertex = 0;
  int colour = 0;
  int cell_count = 0;
  int cells[4] = {0, 0, 0, 0};         // into the pass's cells
  int edge_in_cell[4] = {0, 0, 0, 0};  // the vertex's cube edge in each
  std::vector<Candidate> candidates;   // [0]: where it is now
  std::array<float, 3> loaded{};       // where it was when the pass began
  bool moved = false;                  // this pass
};

// What a position of one vertex does to the triangles its move can change: their
// fold-overs, and their qualities clamped at the threshold, sorted ascending. Better is
// fewer fold-overs, then the larger list in lexicographic order ("leximin"): a move that
// lifts one of two equally bad triangles counts, so two bad triangles sharing a polygon
// are repaired one vertex at a time. Clamping leaves triangles above the threshold alone.
struct Score {
  static constexpr int kMax = 4 * CaseTable::kMaxTriangles;  // four cells around an edge
  int folds = 0;
  int count = 0;
  double q[kMax];
  void add(double quality, bool fold) {
    folds += fold;
    q[count++] = quality;
  }
  void finish(double threshold) {
    for (int i = 0; i < count; ++i) q[i] = std::min(q[i], threshold);
    std::sort(q, q + count);
  }
  double worst() const { return count ? q[0] : 1.0; }
  bool better_than(const Score& o) const {
    if (folds != o.folds) return folds < o.folds;
    for (int i = 0; i < std::min(count, o.count); ++i)
      if (q[i] != o.q[i]) return q[i] > o.q[i];
    return false;
  }
};

class Repairer {
 public:
  Repairer(Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges, const Buffer<std::uint64_t>& triangle_cells,
           const CaseTable& table, double isovalue, const CutPolicy& used, const SampleField& field,
           const RepairParams& params)
      : mesh_(mesh), vertex_edges_(vertex_edges), table_(table), iso_(isovalue),
        policies_(repair_candidate_policies(used)), in_float_(places_in_float(field.type())),
        float_rules_(policies_.begin(), policies_.end()), double_rules_(policies_.begin(), policies_.end()), field_(field), grid_(field.dims()), spacing_(field.spacing()),
        origin_(field.origin()), params_(params), by_cell_(triangle_cells), triangle_cells_(triangle_cells) {}

  ExtractStats::Repair run() {
    ExtractStats::Repair stats;
    std::vector<std::uint64_t> bad = cells_with_bad_triangles();
    std::map<std::uint32_t, std::array<float, 3>> original;  // first position of every vertex moved
    std::vector<std::uint64_t> visited;
    for (int pass = 1; pass <= params_.passes && !bad.empty(); ++pass) {
      stats.passes = pass;
      load_pass(bad);
      sweep();
      // Single moves are stuck: try the bad triangles' vertices in pairs.
      if (!any_moved()) pair_sweep();
      const std::size_t moved = record_moves(original);
      std::vector<std::uint64_t> ids(cells_.size());
      for (std::size_t i = 0; i < cells_.size(); ++i) ids[i] = cells_[i].id;
      std::vector<std::uint64_t> merged;
      std::set_union(visited.begin(), visited.end(), ids.begin(), ids.end(), std::back_inserter(merged));
      visited.swap(merged);
      if (moved == 0) break;
      bad = still_bad();
    }
    for (const auto& [v, p] : original)
      stats.vertices_changed += !std::equal(p.begin(), p.end(), mesh_.positions.data() + 3 * std::size_t(v));
    stats.foldovers = count_foldovers(visited);
    return stats;
  }

 private:
  Point3d position(std::uint32_t v) const {
    const float* p = mesh_.positions.data() + 3 * std::size_t(v);
    return {p[0], p[1], p[2]};
  }

  // Every cell holding a triangle below the threshold, ascending (the whole mesh once).
  std::vector<std::uint64_t> cells_with_bad_triangles() const {
    const std::size_t n = mesh_.triangle_count();
    Buffer<std::uint8_t> flag(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
      for (std::size_t t = r.begin(); t != r.end(); ++t) {
        const std::uint32_t* v = mesh_.triangles.data() + 3 * t;
        flag[t] = radius_ratio(position(v[0]), position(v[1]), position(v[2])) < params_.threshold;
      }
    });
    std::vector<std::uint64_t> cells;
    for (std::size_t t = 0; t < n; ++t)
      if (flag[t]) cells.push_back(triangle_cells_[t]);
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    return cells;
  }

  // The cells of this pass still holding a triangle below the threshold.
  std::vector<std::uint64_t> still_bad() const {
    std::vector<std::uint8_t> flag(cells_.size(), 0);
    tbb::parallel_for(std::size_t(0), cells_.size(), [&](std::size_t i) {
      const RepairCell& c = cells_[i];
      for (int s = 0; s < c.slot_count; ++s) {
        const std::uint32_t* v = mesh_.triangles.data() + 3 * c.slots[std::size_t(s)];
        if (radius_ratio(position(v[0]), position(v[1]), position(v[2])) < params_.threshold) flag[i] = 1;
      }
    });
    std::vector<std::uint64_t> cells;
    for (std::size_t i = 0; i < cells_.size(); ++i)
      if (flag[i]) cells.push_back(cells_[i].id);
    return cells;
  }

  // The vertices of the bad cells' triangles (by edge key), the cells around them and
  // their candidates.
  void load_pass(const std::vector<std::uint64_t>& bad) {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> vertices;  // (edge key, vertex)
    for (std::uint64_t cell : bad) {
      std::uint64_t slots[CaseTable::kMaxTriangles];
      const int n = by_cell_.find(cell, slots);
      for (int s = 0; s < n; ++s)
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t v = mesh_.triangles[3 * slots[s] + k];
          vertices.emplace_back(vertex_edges_[v], v);
        }
    }
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());

    work_.assign(vertices.size(), WorkVertex{});
    std::vector<std::uint64_t> cell_ids;
    std::vector<std::array<std::uint64_t, 4>> around(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      WorkVertex& w = work_[i];
      w.key = vertices[i].first;
      w.vertex = vertices[i].second;
      const GridEdge e = decode_edge(w.key, grid_);
      w.colour = colour_of(e);
      w.cell_count = repair::cells_around(e, grid_, around[i].data(), w.edge_in_cell);
      cell_ids.insert(cell_ids.end(), around[i].begin(), around[i].begin() + w.cell_count);
    }
    std::sort(cell_ids.begin(), cell_ids.end());
    cell_ids.erase(std::unique(cell_ids.begin(), cell_ids.end()), cell_ids.end());
    cells_.assign(cell_ids.size(), RepairCell{});
    tbb::parallel_for(std::size_t(0), cell_ids.size(), [&](std::size_t i) {
      cells_[i] = repair::load_cell(cell_ids[i], mesh_, vertex_edges_, by_cell_, table_, iso_, field_);
    });
    for (std::size_t i = 0; i < work_.size(); ++i) {
      WorkVertex& w = work_[i];
      for (int k = 0; k < w.cell_count; ++k)
        w.cells[k] = int(std::lower_bound(cell_ids.begin(), cell_ids.end(), around[i][std::size_t(k)]) - cell_ids.begin());
    }
    tbb::parallel_for(std::size_t(0), work_.size(), [&](std::size_t i) {
      WorkVertex& w = work_[i];
      w.candidates = candidates(w);
      std::copy(w.candidates[0].position, w.candidates[0].position + 3, w.loaded.begin());
    });
  }

  std::vector<Candidate> candidates(const WorkVertex& w) const {
    const GridEdge e = decode_edge(w.key, grid_);
    const bool normals = !mesh_.normals.empty();
    std::vector<Candidate> out;
    out.reserve(policies_.size() + 1);
    Candidate now{};
    for (int a = 0; a < 3; ++a) {
      now.position[a] = mesh_.positions[3 * std::size_t(w.vertex) + a];
      if (normals) now.normal[a] = mesh_.normals[3 * std::size_t(w.vertex) + a];
    }
    out.push_back(now);
    ExtractStats ignored;
    for (std::size_t k = 0; k < policies_.size(); ++k) {
      const PlacedVertex p = in_float_ ? place_vertex(field_, e.p, e.axis, iso_, float_rules_[k], normals, false, ignored)
                                       : place_vertex(field_, e.p, e.axis, iso_, double_rules_[k], normals, false, ignored);
      Candidate c{};
      bool finite = true;
      for (int a = 0; a < 3; ++a) {
        c.position[a] = float(p.position[a]);
        c.normal[a] = float(p.normal[a]);
        finite &= std::isfinite(c.position[a]);
      }
      if (finite) out.push_back(c);
    }
    return out;
  }

  // The positions of a cell's polygon with the visited vertex at `at`.
  void polygon_points(const RepairCell& cell, const CaseTable::Polygon& poly, std::uint32_t vertex, const Point3d& at,
                      Point3d* p) const {
    for (int k = 0; k < poly.size; ++k) {
      const std::uint32_t v = cell.vertex[std::size_t(poly.edges[k])];
      p[k] = v == vertex ? at : position(v);
    }
  }

  // A tentative move of one or two work vertices to candidate positions.
  struct Move {
    int count = 0;
    WorkVertex* who[2] = {nullptr, nullptr};
    std::size_t choice[2] = {0, 0};  // candidate indices
    Point3d at[2];

    void set(int i, WorkVertex& w, std::size_t k) {
      who[i] = &w;
      choice[i] = k;
      const float* p = w.candidates[k].position;
      at[i] = {p[0], p[1], p[2]};
    }
    // The movers' cells, each once, with the cube edges of the movers in it.
    int cells(int index[8], std::uint16_t moved_edges[8]) const {
      int n = 0;
      for (int i = 0; i < count; ++i)
        for (int k = 0; k < who[i]->cell_count; ++k) {
          int j = 0;
          while (j < n && index[j] != who[i]->cells[k]) ++j;
          if (j == n) index[n] = who[i]->cells[k], moved_edges[n++] = 0;
          moved_edges[j] = std::uint16_t(moved_edges[j] | (1u << who[i]->edge_in_cell[k]));
        }
      return n;
    }
    // Where vertex v is during the move.
    Point3d where(std::uint32_t v, const Point3d& now) const {
      for (int i = 0; i < count; ++i)
        if (who[i]->vertex == v) return at[i];
      return now;
    }
  };

  // Quality and fold-overs of the triangles the move can change.
  Score score(const Move& m) const {
    Score s;
    auto add = [&](const RepairCell& cell, const Point3d& a, const Point3d& b, const Point3d& c) {
      s.add(radius_ratio(a, b, c), repair::folded(cell, spacing_, origin_, a, b, c));
    };
    int index[8];
    std::uint16_t moved[8];
    const int n = m.cells(index, moved);
    for (int k = 0; k < n; ++k) {
      const RepairCell& cell = cells_[std::size_t(index[k])];
      if (table_.dynamic) {
        for (int i = 0; i < table_.polygon_count[cell.case_index]; ++i) {
          const CaseTable::Polygon& poly = table_.polygons[cell.case_index][i];
          Point3d p[CaseTable::kMaxPolygonSize];
          bool touched = false;
          for (int c = 0; c < poly.size; ++c) {
            touched |= (moved[k] >> poly.edges[c]) & 1;
            const std::uint32_t v = cell.vertex[std::size_t(poly.edges[c])];
            p[c] = m.where(v, position(v));
          }
          if (!touched) continue;  // this polygon keeps its corners and so its triangles
          const std::size_t best = best_triangulation(poly, p).index;
          for (const LocalTriangle& t : polygon_triangulations(poly.size)[best]) add(cell, p[t[0]], p[t[1]], p[t[2]]);
        }
      } else {
        for (int j = 0; j < cell.slot_count; ++j) {
          const std::uint32_t* v = mesh_.triangles.data() + 3 * cell.slots[std::size_t(j)];
          const Point3d a = position(v[0]), b = position(v[1]), c = position(v[2]);
          const Point3d ma = m.where(v[0], a), mb = m.where(v[1], b), mc = m.where(v[2], c);
          if (ma == a && mb == b && mc == c && !moves_any(m, v)) continue;
          add(cell, ma, mb, mc);
        }
      }
    }
    s.finish(params_.threshold);
    return s;
  }

  static bool moves_any(const Move& m, const std::uint32_t* v) {
    for (int i = 0; i < m.count; ++i)
      if (m.who[i]->vertex == v[0] || m.who[i]->vertex == v[1] || m.who[i]->vertex == v[2]) return true;
    return false;
  }

  // The cell's triangles by the dynamic rule on the current positions, written into its
  // slots in ascending order (polygon by polygon, as the kernel emits them).
  void retriangulate(const RepairCell& cell) {
    int slot = 0;
    for (int i = 0; i < table_.polygon_count[cell.case_index]; ++i) {
      const CaseTable::Polygon& poly = table_.polygons[cell.case_index][i];
      Point3d p[CaseTable::kMaxPolygonSize];
      for (int k = 0; k < poly.size; ++k) p[k] = position(cell.vertex[std::size_t(poly.edges[k])]);
      const std::size_t best = poly.size > 3 ? best_triangulation(poly, p).index : 0;
      for (const LocalTriangle& t : polygon_triangulations(poly.size)[best]) {
        const std::uint64_t s = cell.slots[std::size_t(slot++)];
        for (int k = 0; k < 3; ++k) mesh_.triangles[3 * s + k] = cell.vertex[std::size_t(poly.edges[t[k]])];
        if (!mesh_.face_groups.empty())
          mesh_.face_groups[s] = std::uint8_t(edge_group(poly.edges[t[0]], poly.edges[t[1]], poly.edges[t[2]]));
      }
    }
  }

  void apply(const Move& m) {
    for (int i = 0; i < m.count; ++i) {
      WorkVertex& w = *m.who[i];
      if (m.choice[i] == 0) continue;
      const Candidate c = w.candidates[m.choice[i]];
      std::copy(c.position, c.position + 3, mesh_.positions.data() + 3 * std::size_t(w.vertex));
      if (!mesh_.normals.empty()) std::copy(c.normal, c.normal + 3, mesh_.normals.data() + 3 * std::size_t(w.vertex));
      w.candidates[0] = c;  // candidate 0 is always where the vertex is
      w.moved = true;
    }
    if (!table_.dynamic) return;
    int index[8];
    std::uint16_t moved[8];
    const int n = m.cells(index, moved);
    for (int k = 0; k < n; ++k) retriangulate(cells_[std::size_t(index[k])]);
  }

  // One vertex: the best candidate, applied when strictly better than staying.
  bool improve(WorkVertex& w) {
    Move stay;
    stay.count = 1;
    stay.set(0, w, 0);
    Score best = score(stay);
    Move chosen = stay;
    for (std::size_t k = 1; k < w.candidates.size(); ++k) {
      Move m = stay;
      m.set(0, w, k);
      if (m.at[0] == stay.at[0]) continue;
      const Score s = score(m);
      if (s.better_than(best)) best = s, chosen = m;
    }
    if (chosen.choice[0] == 0) return false;
    apply(chosen);
    return true;
  }

  // Two vertices of a bad triangle at once: every pair of their candidates. For the
  // local optima of single moves (each vertex alone would make some triangle worse).
  bool improve_pair(WorkVertex& u, WorkVertex& w) {
    Move stay;
    stay.count = 2;
    stay.set(0, u, 0);
    stay.set(1, w, 0);
    Score best = score(stay);
    Move chosen = stay;
    for (std::size_t i = 0; i < u.candidates.size(); ++i)
      for (std::size_t j = 0; j < w.candidates.size(); ++j) {
        if (i == 0 && j == 0) continue;
        Move m = stay;
        m.set(0, u, i);
        m.set(1, w, j);
        if (m.at[0] == stay.at[0] && m.at[1] == stay.at[1]) continue;
        const Score s = score(m);
        if (s.better_than(best)) best = s, chosen = m;
      }
    if (chosen.choice[0] == 0 && chosen.choice[1] == 0) return false;
    apply(chosen);
    return true;
  }

  // Serial, in key order: pairs of vertices of the triangles still below the threshold.
  void pair_sweep() {
    std::vector<std::pair<std::uint64_t, std::uint64_t>> pairs;
    for (const RepairCell& cell : cells_)
      for (int s = 0; s < cell.slot_count; ++s) {
        const std::uint32_t* v = mesh_.triangles.data() + 3 * cell.slots[std::size_t(s)];
        if (!(radius_ratio(position(v[0]), position(v[1]), position(v[2])) < params_.threshold)) continue;
        std::uint64_t k[3] = {vertex_edges_[v[0]], vertex_edges_[v[1]], vertex_edges_[v[2]]};
        std::sort(k, k + 3);
        pairs.insert(pairs.end(), {{k[0], k[1]}, {k[0], k[2]}, {k[1], k[2]}});
      }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    auto find = [&](std::uint64_t key) -> WorkVertex* {
      const auto it = std::lower_bound(work_.begin(), work_.end(), key,
                                       [](const WorkVertex& w, std::uint64_t k) { return w.key < k; });
      return it != work_.end() && it->key == key ? &*it : nullptr;
    };
    for (const auto& [a, b] : pairs) {
      WorkVertex *u = find(a), *w = find(b);
      if (u && w) improve_pair(*u, *w);  // else a triangle that turned bad this pass: the next pass visits it
    }
  }

  // One sweep over the work vertices, colour class by colour class (each in parallel:
  // its vertices share no cell, so the result is that of a serial sweep).
  void sweep() {
    std::vector<std::vector<std::size_t>> classes(kColours);
    for (std::size_t i = 0; i < work_.size(); ++i) classes[std::size_t(work_[i].colour)].push_back(i);
    for (const auto& members : classes)
      tbb::parallel_for(std::size_t(0), members.size(), [&](std::size_t j) { improve(work_[members[j]]); });
  }

  bool any_moved() const {
    return std::any_of(work_.begin(), work_.end(), [](const WorkVertex& w) { return w.moved; });
  }

  // Remembers where each vertex moved this pass was before it (the first time only);
  // returns how many moved.
  std::size_t record_moves(std::map<std::uint32_t, std::array<float, 3>>& original) const {
    std::size_t count = 0;
    for (const WorkVertex& w : work_)
      if (w.moved) ++count, original.emplace(w.vertex, w.loaded);
    return count;
  }

  std::size_t count_foldovers(const std::vector<std::uint64_t>& cells) const {
    std::size_t folds = 0;
    for (std::uint64_t id : cells) {
      const RepairCell cell = repair::load_cell(id, mesh_, vertex_edges_, by_cell_, table_, iso_, field_);
      for (int s = 0; s < cell.slot_count; ++s) {
        const std::uint32_t* v = mesh_.triangles.data() + 3 * cell.slots[std::size_t(s)];
        folds += repair::folded(cell, spacing_, origin_, position(v[0]), position(v[1]), position(v[2]));
      }
    }
    return folds;
  }

  Mesh& mesh_;
  const Buffer<std::uint64_t>& vertex_edges_;
  const CaseTable& table_;
  const double iso_;
  const std::vector<CutPolicy> policies_;
  // The policies in the field's placement precision (engine/vertex_placement.h).
  const bool in_float_;
  const std::vector<PlacementRule<float>> float_rules_;
  const std::vector<PlacementRule<double>> double_rules_;
  const SampleField& field_;
  const Dims grid_;
  const Vec3 spacing_, origin_;
  const RepairParams params_;
  const repair::TrianglesByCell by_cell_;
  const Buffer<std::uint64_t>& triangle_cells_;
  std::vector<WorkVertex> work_;  // this pass's vertices, by edge key
  std::vector<RepairCell> cells_; // the cells around them, by id
};

}  // namespace

ExtractStats::Repair repair_mesh(Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                                 const Buffer<std::uint64_t>& triangle_cells, const CaseTable& table, double isovalue,
                                 const CutPolicy& used, const SampleField& field, const RepairParams& params) {
  const auto start = std::chrono::steady_clock::now();
  if (vertex_edges.size() != mesh.vertex_count() || triangle_cells.size() != mesh.triangle_count())
    throw Error(ErrorCode::InvalidArgument, "repair: one edge key per vertex and one cell per triangle are needed");
  ExtractStats::Repair stats =
      Repairer(mesh, vertex_edges, triangle_cells, table, isovalue, used, field, params).run();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

}  // namespace eg
