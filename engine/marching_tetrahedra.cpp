// Marching Tetrahedra: one kernel, the lattice (Kuhn or BCC) given as data
// (engine/tet_lattice.h).
//
// Passes, as in the cube kernel (rows are grid rows (y, z); the centres of cell row
// (y, z) belong to grid row (y, z)):
//   0. scan: per row and block of kBlock samples, whether some sample is below, some
//      above, some NaN. Where all samples a block of work reads (x .. x + reach, the same
//      in y and z) are below, or all are above, so are the cell centres (a mean lies
//      between the smallest and the largest summand, in floating point too), no lattice
//      edge is active and the block is skipped: the later passes visit only the other
//      blocks, and the result is exactly that of visiting every cell;
//   1. count: per row, the used active lattice edges of each type anchored in the row,
//      and the triangles of the cell row;
//   2. prefix sums: vertex and triangle offsets per row (serial, one addition per row);
//   3. vertices: one per used active edge, placed by the cut policy;
//   4. triangles: per cell row, the vertex id of every edge from the per-row offsets and
//      a running count along x (rank arrays), then the tetrahedra's cases.
// A lattice edge is "used" when some tetrahedron that exists and has no NaN point
// contains it, so every vertex made is referenced: no compaction pass.
#include "engine/marching_tetrahedra.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <tuple>
#include <vector>

#include "engine/grid_keys.h"
#include "engine/kernel_box.h"
#include "engine/progress.h"
#include "engine/quality.h"
#include "engine/row_passes.h"
#include "engine/tet_lattice.h"
#include "engine/vertex_placement.h"
#include "engine/voxel_dispatch.h"

namespace eg {
namespace {

using namespace tet;  // the lattice description

enum : std::uint8_t { kAbove = 0, kBelow = 1, kNaN = 2, kOutside = 4 };

inline bool active(std::uint8_t a, std::uint8_t b) { return (a ^ b) == 1; }

// Per-task scratch: the states of the (kind, dy, dz) rows around a row, and the rank
// arrays of one cell row. (Per volume the kernel keeps only per-row counts and one flag
// byte per kBlock samples.)
struct Scratch {
  Scratch(std::int64_t X, std::size_t keys) : states(8 * std::size_t(X)), ranks(keys * std::size_t(X + 1)) {}
  Buffer<std::uint8_t> states;
  Buffer<std::uint32_t> ranks;
  std::vector<std::pair<std::int64_t, std::int64_t>> spans;  // x ranges of work, [first, last)
  ExtractStats tally;
  std::uint8_t* row(int kind, int dy, int dz, std::int64_t X) { return states.data() + std::size_t((kind * 4 + dy * 2 + dz) * X); }
  std::uint32_t* rank(int key, std::int64_t X) { return ranks.data() + std::size_t(key) * std::size_t(X + 1); }
};

struct RowInfo {
  std::uint32_t triangles = 0;  // of the cell row starting here
};

using Spans = std::vector<std::pair<std::int64_t, std::int64_t>>;

constexpr std::int64_t kBlock = 16;  // samples per block of the scan
enum : std::uint8_t { kSomeBelow = 1, kSomeAbove = 2, kSomeNaN = 4 };

template <class T>
class Kernel {
  using Real = PlacementReal<T>;

 public:
  Kernel(const VolumeView& v, const MarchingTetrahedraParams& p)
      : lat_(lattice(p.cell)),
        data_(static_cast<const T*>(v.data)),
        X_(v.dims[0]), Y_(v.dims[1]), Z_(v.dims[2]),
        spacing_(v.spacing), origin_(v.origin),
        iso_(p.isovalue), gain_(p.cut.gain), rule_(p.cut), normals_(p.normals), face_groups_(p.face_groups),
        types_(lat_.edges.size()),
        progress_(p.progress, 4.0 * double(v.dims[1] * v.dims[2])),
        stats_(p.stats), vertex_edges_(p.vertex_edges) {
    for (int a = 0; a < 3; ++a) {
      O_[a] = p.offset[a];
      G_[a] = p.grid[a];
      cell_lo_[a] = p.box_lo[a] - p.offset[a];
      cell_end_[a] = p.box_hi[a] - p.offset[a];
    }
  }

  Mesh run() {
    const std::int64_t rows = Y_ * Z_;
    blocks_ = (X_ + kBlock - 1) / kBlock;
    block_flags_.resize(std::size_t(rows * blocks_));
    for_rows(rows, [&](std::int64_t r, Scratch&) { scan_row(r); });
    rows_.resize(std::size_t(rows));
    counts_.resize(std::size_t(rows) * types_);
    for_rows(rows, [&](std::int64_t r, Scratch& s) { count_row(r, s); });
    const auto [vertices, triangles] = prefix_sums();
    Mesh mesh = allocate_mesh(vertices, triangles, normals_, face_groups_);
    if (vertex_edges_) vertex_edges_->resize(vertices);
    for_rows(rows, [&](std::int64_t r, Scratch& s) { place_vertices(r, s, mesh); });
    for_rows(rows, [&](std::int64_t r, Scratch& s) { emit_triangles(r, s, mesh); });
    progress_.finish();
    if (stats_) *stats_ = tally_.total();
    return mesh;
  }

 private:
  template <class F>
  void for_rows(std::int64_t rows, const F& body) {
    for_each_row(rows, 8192 / X_, progress_, [&] { return Scratch(X_, lat_.rank_keys.size()); }, body, [&](Scratch& s) { tally_.add(s.tally); });
  }



  // ---- values and states -------------------------------------------------------------
  std::int64_t index(std::int64_t x, std::int64_t y, std::int64_t z) const { return x + X_ * (y + Y_ * z); }
  double sample(std::int64_t x, std::int64_t y, std::int64_t z) const { return double(data_[index(x, y, z)]); }

  // The trilinear interpolant at the centre of cell (x, y, z): the mean of its corners,
  // always summed in this order so that every use of a centre sees the same value.
  double centre_value(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const T* p = data_ + index(x, y, z);
    const std::int64_t sy = X_, sz = X_ * Y_;
    const double s = ((double(p[0]) + double(p[1])) + (double(p[sy]) + double(p[sy + 1]))) +
                     ((double(p[sz]) + double(p[sz + 1])) + (double(p[sz + sy]) + double(p[sz + sy + 1])));
    return s * 0.125;
  }
  double value(int kind, std::int64_t x, std::int64_t y, std::int64_t z) const {
    return kind ? centre_value(x, y, z) : sample(x, y, z);
  }
  std::uint8_t state_of(double v) const {
    return std::uint8_t((v < iso_) | ((v != v) << 1));  // value < isovalue; NaN apart
  }
  std::uint8_t state(int kind, std::int64_t x, std::int64_t y, std::int64_t z) const {
    return state_of(value(kind, x, y, z));
  }

  // Extent of points of a kind along each axis: grid points N, centres N - 1.
  bool in_range(int kind, std::int64_t x, std::int64_t y, std::int64_t z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < X_ - kind && y < Y_ - kind && z < Z_ - kind;
  }

  // Pass 0: the block flags of one row.
  void scan_row(std::int64_t r) {
    const T* v = data_ + r * X_;
    std::uint8_t* flags = block_flags_.data() + r * blocks_;
    std::uint8_t all = 0;
    for (std::int64_t b = 0; b < blocks_; ++b) {
      const std::int64_t end = std::min(X_, (b + 1) * kBlock);
      std::uint8_t below = 0, above = 0, nan = 0;
      for (std::int64_t x = b * kBlock; x < end; ++x) {
        const double f = double(v[x]);
        below |= f < iso_;
        above |= f >= iso_;
        nan |= f != f;
      }
      flags[b] = std::uint8_t(below * kSomeBelow | above * kSomeAbove | nan * kSomeNaN);
      all |= flags[b];
    }
    if (all & kSomeNaN) has_nan_.store(true, std::memory_order_relaxed);
  }

  // The x ranges of row r's work (edges anchored in the row, cells of its cell row) that
  // are not provably empty: unions of blocks whose samples, over the rows y .. y + reach,
  // z .. z + reach and the next block (for x + reach), are not all on one side. With
  // `extra` = 1, the rows up to y + reach + 1, z + reach + 1: a superset of the spans of
  // the rows (y + 1, z), (y, z + 1), (y + 1, z + 1).
  void spans(std::int64_t r, Spans& out, int extra = 0) const {
    out.clear();
    const std::int64_t y = r % Y_, z = r / Y_, reach = lat_.reach + extra;
    const std::int64_t y_end = std::min(Y_, y + reach + 1), z_end = std::min(Z_, z + reach + 1);
    for (std::int64_t b = 0; b < blocks_; ++b) {
      std::uint8_t f = 0;
      for (std::int64_t zz = z; zz < z_end; ++zz)
        for (std::int64_t yy = y; yy < y_end; ++yy) {
          const std::uint8_t* row = block_flags_.data() + (yy + Y_ * zz) * blocks_;
          f |= row[b];
          if (b + 1 < blocks_) f |= row[b + 1];
        }
      if (f == kSomeBelow || f == kSomeAbove) continue;
      const std::int64_t first = b * kBlock, last = std::min(X_, (b + 1) * kBlock);
      if (!out.empty() && out.back().second == first)
        out.back().second = last;
      else
        out.push_back({first, last});
    }
  }

  // States of the rows a row's work needs; rows (and the last centre of a centre row)
  // outside the volume are kOutside, which only the all-equal cell test reads.
  // Only the samples x .. x + reach of x in `work` are classified.
  void load(std::int64_t r, Scratch& s, const Spans& work) const {
    const std::int64_t y = r % Y_, z = r / Y_;
    for (int kind = 0; kind < 2; ++kind)
      for (int dy = 0; dy < 2; ++dy)
        for (int dz = 0; dz < 2; ++dz) {
          if (!lat_.rows[kind][dy][dz]) continue;
          std::uint8_t* out = s.row(kind, dy, dz, X_);
          const std::int64_t yy = y + dy, zz = z + dz;
          if (!in_range(kind, 0, yy, zz)) {
            std::memset(out, kOutside, std::size_t(X_));
            continue;
          }
          for (const auto& [first, last] : work) {
            const std::int64_t end = std::min(X_ - kind, last + lat_.reach);
            if (kind == 0) {
              const T* v = data_ + index(0, yy, zz);
              for (std::int64_t x = first; x < end; ++x) out[x] = state_of(double(v[x]));
            } else {
              for (std::int64_t x = first; x < end; ++x) out[x] = state_of(centre_value(x, yy, zz));
            }
          }
          if (kind == 1) out[X_ - 1] = kOutside;
        }
  }

  // ---- lattice edges -----------------------------------------------------------------
  // The cell (x, y, z) is the box's and its tetrahedron t lies inside the grid.
  bool in_box(int axis, std::int64_t c) const { return c >= cell_lo_[axis] && c < cell_end_[axis]; }
  bool tet_inside(const LatticeTet& t, int axis, std::int64_t c) const { return c + O_[axis] + t.lim[axis] < G_[axis]; }
  bool tet_exists(const LatticeTet& t, std::int64_t x, std::int64_t y, std::int64_t z) const {
    return in_box(0, x) && in_box(1, y) && in_box(2, z) && tet_inside(t, 0, x) && tet_inside(t, 1, y) &&
           tet_inside(t, 2, z);
  }
  bool tet_has_nan(const LatticeTet& t, std::int64_t x, std::int64_t y, std::int64_t z) const {
    for (const PointRef& p : t.v)
      if (state(p.kind, x + p.d[0], y + p.d[1], z + p.d[2]) & kNaN) return true;
    return false;
  }
  // Whether an active edge of type `type` at base (x, y, z) gets a vertex: some
  // tetrahedron that exists and has no NaN point contains it.
  bool used(int type, std::int64_t x, std::int64_t y, std::int64_t z) const {
    const bool nan = has_nan_.load(std::memory_order_relaxed);
    for (const Occurrence& o : lat_.occurrences[std::size_t(type)]) {
      const LatticeTet& t = lat_.tets[std::size_t(o.tet)];
      const std::int64_t cx = x + o.cell[0], cy = y + o.cell[1], cz = z + o.cell[2];
      if (tet_exists(t, cx, cy, cz) && !(nan && tet_has_nan(t, cx, cy, cz))) return true;
    }
    return false;
  }

  // Calls f(x) for every used active edge of `type` anchored in the row (y + dy, z + dz),
  // by increasing x; the states are those loaded for the row (y, z).
  template <class F>
  void for_each_edge(Scratch& s, const Spans& work, int type, int dy, int dz, std::int64_t y, std::int64_t z,
                     const F& f) const {
    const EdgeType& e = lat_.edges[std::size_t(type)];
    const std::int64_t yy = y + dy, zz = z + dz;
    if (!in_range(e.from_kind, 0, yy, zz) || !in_range(e.to.kind, 0, yy + e.to.d[1], zz + e.to.d[2])) return;
    const std::int64_t end = std::min(X_ - e.from_kind, X_ - e.to.kind - e.to.d[0]);
    const std::uint8_t* a = s.row(e.from_kind, dy, dz, X_);
    const std::uint8_t* b = s.row(e.to.kind, dy + e.to.d[1], dz + e.to.d[2], X_) + e.to.d[0];
    for (const auto& [first, last] : work)
      for (std::int64_t x = first, stop = std::min(last, end); x < stop; ++x)
        if (active(a[x], b[x]) && used(type, x, yy, zz)) f(x);
  }

  // Calls f(x, tet, mask) for every tetrahedron of the cell row (y, z) with a surface.
  template <class F>
  void for_each_tet(Scratch& s, const Spans& work, std::int64_t y, std::int64_t z, const F& f) const {
    const std::size_t np = lat_.cell_points.size();
    const std::uint8_t* prow[16];
    for (std::size_t i = 0; i < np; ++i) {
      const PointRef& p = lat_.cell_points[i];
      prow[i] = s.row(p.kind, p.d[1], p.d[2], X_) + p.d[0];
    }
    const std::uint8_t* trow[64][4];
    bool row_ok[64];
    const std::size_t nt = lat_.tets.size();
    for (std::size_t k = 0; k < nt; ++k) {
      const LatticeTet& t = lat_.tets[k];
      row_ok[k] = in_box(1, y) && in_box(2, z) && tet_inside(t, 1, y) && tet_inside(t, 2, z);
      for (int i = 0; i < 4; ++i) trow[k][i] = s.row(t.v[i].kind, t.v[i].d[1], t.v[i].d[2], X_) + t.v[i].d[0];
    }
    for (const auto& [first, last] : work)
    for (std::int64_t x = std::max(first, cell_lo_[0]), stop = std::min(last, cell_end_[0]); x < stop; ++x) {
      std::uint8_t any = 0, all = 0xff;
      for (std::size_t i = 0; i < np; ++i) {
        any |= prow[i][x];
        all &= prow[i][x];
      }
      if (any == all) continue;  // every point on one side (or all NaN): nothing here
      for (std::size_t k = 0; k < nt; ++k) {
        const LatticeTet& t = lat_.tets[k];
        if (!row_ok[k] || !tet_inside(t, 0, x)) continue;
        const std::uint8_t s0 = trow[k][0][x], s1 = trow[k][1][x], s2 = trow[k][2][x], s3 = trow[k][3][x];
        if ((s0 | s1 | s2 | s3) & kNaN) continue;
        const int mask = s0 | (s1 << 1) | (s2 << 2) | (s3 << 3);
        if (mask == 0 || mask == 15) continue;
        f(x, k, mask);
      }
    }
  }

  // ---- passes ------------------------------------------------------------------------
  void count_row(std::int64_t r, Scratch& s) {
    std::uint32_t* counts = counts_.data() + std::size_t(r) * types_;
    std::fill(counts, counts + types_, 0u);
    rows_[std::size_t(r)].triangles = 0;
    spans(r, s.spans);
    if (s.spans.empty()) return;
    load(r, s, s.spans);
    const std::int64_t y = r % Y_, z = r / Y_;
    for (std::size_t t = 0; t < types_; ++t) {
      std::uint32_t n = 0;
      for_each_edge(s, s.spans, int(t), 0, 0, y, z, [&](std::int64_t) { ++n; });
      counts[t] = n;
    }
    std::uint32_t triangles = 0;
    if (y + 1 < Y_ && z + 1 < Z_)
      for_each_tet(s, s.spans, y, z,
                   [&](std::int64_t, std::size_t k, int mask) { triangles += lat_.tets[k].cases[mask].count; });
    rows_[std::size_t(r)].triangles = triangles;
  }

  std::pair<std::size_t, std::size_t> prefix_sums() {
    return row_offsets(
        rows_.size(),
        [&](std::size_t r) {
          std::uint64_t v = 0;
          for (std::size_t k = 0; k < types_; ++k) v += counts_[r * types_ + k];
          return v;
        },
        [&](std::size_t r) { return std::uint64_t(rows_[r].triangles); }, vertex_base_, triangle_base_);
  }

  // The first vertex id of the edges of `type` anchored in row r.
  std::uint64_t type_base(std::size_t r, int type) const {
    std::uint64_t b = vertex_base_[r];
    for (int k = 0; k < type; ++k) b += counts_[r * types_ + std::size_t(k)];
    return b;
  }

  // Central differences in world units (one-sided at the grid boundary).
  void grid_gradient(std::int64_t x, std::int64_t y, std::int64_t z, double g[3]) const {
    const std::int64_t p[3] = {x + O_[0], y + O_[1], z + O_[2]}, stride[3] = {1, X_, X_ * Y_};
    const std::int64_t* n = G_;
    const std::int64_t i = index(x, y, z);
    for (int a = 0; a < 3; ++a) {
      const std::int64_t lo = p[a] > 0 ? i - stride[a] : i, hi = p[a] + 1 < n[a] ? i + stride[a] : i;
      const double h = double((p[a] + 1 < n[a]) + (p[a] > 0)) * spacing_[a];
      g[a] = h > 0 ? (double(data_[hi]) - double(data_[lo])) / h : 0.0;
    }
  }
  // The gradient of the trilinear interpolant at a cell centre: the mean difference
  // along the cell's four edges of each axis.
  void centre_gradient(std::int64_t x, std::int64_t y, std::int64_t z, double g[3]) const {
    const std::int64_t stride[3] = {1, X_, X_ * Y_};
    const T* p = data_ + index(x, y, z);
    for (int a = 0; a < 3; ++a) {
      const std::int64_t s = stride[a], u = stride[(a + 1) % 3], w = stride[(a + 2) % 3];
      double d = 0;
      for (const std::int64_t o : {std::int64_t(0), u, w, u + w}) d += double(p[o + s]) - double(p[o]);
      g[a] = d / (4.0 * spacing_[a]);
    }
  }

  void write_vertex(Mesh& mesh, std::size_t id, int type, std::int64_t x, std::int64_t y, std::int64_t z,
                    ExtractStats& tally) const {
    const EdgeType& e = lat_.edges[std::size_t(type)];
    const std::int64_t b[3] = {x + e.to.d[0], y + e.to.d[1], z + e.to.d[2]};
    const double f0 = value(e.from_kind, x, y, z), f1 = value(e.to.kind, b[0], b[1], b[2]);
    // The cube kernel's rule (engine/vertex_placement.h), so that Kuhn's axis edges get
    // the cube's vertices bit for bit.
    const Real t_plain = plain_cut(Real(f0), Real(f1), Real(iso_));
    const Real t = cut_parameter(t_plain, rule_);
    // Global grid coordinates, so that a brick places its vertices as the whole grid does.
    const double ia[3] = {double(x + O_[0]) + 0.5 * e.from_kind, double(y + O_[1]) + 0.5 * e.from_kind,
                          double(z + O_[2]) + 0.5 * e.from_kind};
    const double ib[3] = {double(b[0] + O_[0]) + 0.5 * e.to.kind, double(b[1] + O_[1]) + 0.5 * e.to.kind,
                          double(b[2] + O_[2]) + 0.5 * e.to.kind};
    float* out = mesh.positions.data() + 3 * id;
    double len2 = 0;
    for (int a = 0; a < 3; ++a) {
      out[a] = float(origin_[a] + ia[a] * spacing_[a] + double(t * Real((ib[a] - ia[a]) * spacing_[a])));
      len2 += (ib[a] - ia[a]) * (ib[a] - ia[a]);
    }
    // Where the vertex's guard counts go (counted: only for a vertex that has one to count,
    // as the cube kernel asks it).
    ExtractStats shared;  // what a vertex another brick counts adds to
    auto mine = [&]() -> ExtractStats& { return counted(type, x, y, z) ? tally : shared; };
    if (t != t_plain) {
      ExtractStats& m = mine();
      ++m.vertices_moved;
      m.max_displacement = std::max(m.max_displacement, std::abs(t - t_plain) * std::sqrt(len2));
    }
    if (!normals_) return;
    double g0[3], g1[3], n[3];
    if (e.from_kind) centre_gradient(x, y, z, g0); else grid_gradient(x, y, z, g0);
    if (e.to.kind) centre_gradient(b[0], b[1], b[2], g1); else grid_gradient(b[0], b[1], b[2], g1);
    double len = 0;
    for (int a = 0; a < 3; ++a) {
      n[a] = -((1 - t) * g0[a] + t * g1[a]);
      len += n[a] * n[a];
    }
    len = std::sqrt(len);
    if (!(len > 1e-12) || !std::isfinite(len)) {
      // Flat field: along the edge, from the above end toward the below end.
      ++mine().flat_gradients;
      len = 0;
      for (int a = 0; a < 3; ++a) {
        n[a] = (ib[a] - ia[a]) * spacing_[a] * (f0 < f1 ? -1.0 : 1.0);
        len += n[a] * n[a];
      }
      len = std::sqrt(len);
    }
    float* nout = mesh.normals.data() + 3 * id;
    for (int a = 0; a < 3; ++a) nout[a] = float(n[a] / len);
  }

  // Whether the vertex of the lattice edge (type, x, y, z) counts in this box's statistics:
  // several bricks make a vertex whose tetrahedra lie in several of them, and only the one
  // holding the lowest such cell (z, then y, then x) counts it, so bricked statistics equal
  // the whole grid's (the cube kernel's `counted`, for any lattice).
  bool counted(int type, std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::int64_t p[3] = {x, y, z};
    std::int64_t best[3] = {0, 0, 0};
    bool found = false;
    for (const tet::Occurrence& o : lat_.occurrences[std::size_t(type)]) {
      const tet::LatticeTet& t = lat_.tets[std::size_t(o.tet)];
      std::int64_t c[3];
      bool exists = true;
      for (int a = 0; a < 3; ++a) {
        c[a] = p[a] + o.cell[a];
        exists = exists && c[a] + O_[a] >= 0 && c[a] + O_[a] + t.lim[a] < G_[a];
      }
      if (!exists) continue;
      if (!found || std::make_tuple(c[2], c[1], c[0]) < std::make_tuple(best[2], best[1], best[0])) {
        std::copy(c, c + 3, best);
        found = true;
      }
    }
    return found && in_box(0, best[0]) && in_box(1, best[1]) && in_box(2, best[2]);
  }

  void place_vertices(std::int64_t r, Scratch& s, Mesh& mesh) const {
    const std::uint32_t* counts = counts_.data() + std::size_t(r) * types_;
    if (std::all_of(counts, counts + types_, [](std::uint32_t c) { return c == 0; })) return;
    spans(r, s.spans);
    load(r, s, s.spans);
    const std::int64_t y = r % Y_, z = r / Y_;
    std::size_t id = vertex_base_[std::size_t(r)];
    for (std::size_t t = 0; t < types_; ++t)
      for_each_edge(s, s.spans, int(t), 0, 0, y, z, [&](std::int64_t x) {
        if (vertex_edges_)
          (*vertex_edges_)[id] = lattice_edge_key(Dims{G_[0], G_[1], G_[2]}, int(types_), x + O_[0], y + O_[1],
                                                  z + O_[2], int(t));
        write_vertex(mesh, id++, int(t), x, y, z, s.tally);
      });
  }

  struct TriangleWriter {
    std::uint32_t* vertices;
    std::uint8_t* groups;  // null unless face groups were asked for
    void put(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint8_t group) {
      vertices[0] = a, vertices[1] = b, vertices[2] = c;
      vertices += 3;
      if (groups) *groups++ = group;
    }
  };

  Point3d vertex_position(const Mesh& mesh, std::uint32_t v) const {
    const float* p = mesh.positions.data() + 3 * std::size_t(v);
    return {p[0], p[1], p[2]};
  }

  void emit_triangles(std::int64_t r, Scratch& s, Mesh& mesh) const {
    if (rows_[std::size_t(r)].triangles == 0) return;
    spans(r, s.spans, 1);
    load(r, s, s.spans);  // spans of the rows (y + dy, z + dz) too, for the rank arrays
    const std::int64_t y = r % Y_, z = r / Y_;
    // Rank arrays: rank[x] = the id of the first used active edge of the key's type and
    // row at or after x, for x in the extended spans and one past each (what the
    // tetrahedra of the row's own spans read). Outside those spans (so also one past
    // each) no edge of the rows (y + dy, z + dz) is active: counting only inside them
    // gives the ids.
    for (std::size_t k = 0; k < lat_.rank_keys.size(); ++k) {
      const RankKey& key = lat_.rank_keys[k];
      const EdgeType& e = lat_.edges[std::size_t(key.type)];
      std::uint32_t* rank = s.rank(int(k), X_);
      const std::int64_t yy = y + key.dy, zz = z + key.dz;
      const std::size_t row = std::size_t(r + key.dy + Y_ * key.dz);
      std::uint32_t next = std::uint32_t(type_base(row, key.type));
      const bool exists = in_range(e.from_kind, 0, yy, zz) && in_range(e.to.kind, 0, yy + e.to.d[1], zz + e.to.d[2]);
      const std::int64_t end = exists ? std::min(X_ - e.from_kind, X_ - e.to.kind - e.to.d[0]) : 0;
      const std::uint8_t* a = s.row(e.from_kind, key.dy, key.dz, X_);
      const std::uint8_t* b = s.row(e.to.kind, key.dy + e.to.d[1], key.dz + e.to.d[2], X_) + e.to.d[0];
      for (const auto& [first, last] : s.spans)
        for (std::int64_t x = first; x <= last; ++x) {
          rank[x] = next;
          if (x < last && x < end && active(a[x], b[x]) && used(key.type, x, yy, zz)) ++next;
        }
    }
    TriangleWriter out{mesh.triangles.data() + 3 * triangle_base_[std::size_t(r)],
                       face_groups_ ? mesh.face_groups.data() + triangle_base_[std::size_t(r)] : nullptr};
    spans(r, s.spans);
    for_each_tet(s, s.spans, y, z, [&](std::int64_t x, std::size_t k, int mask) {
      const LatticeTet& t = lat_.tets[k];
      const TetCase& c = t.cases[mask];
      std::uint32_t id[6];
      for (int e = 0; e < 6; ++e) id[e] = s.rank(t.edge[e].rank_key, X_)[x + t.edge[e].anchor[0]];
      int diag = 0;
      if (c.count == 2) {
        // The diagonal with the better worst radius ratio; the first on ties.
        double worst[2];
        for (int d = 0; d < 2; ++d) {
          worst[d] = 2.0;
          for (const TetTriangle& tri : c.tri[d])
            worst[d] = std::min(worst[d], radius_ratio(vertex_position(mesh, id[tri.edges[0]]),
                                                       vertex_position(mesh, id[tri.edges[1]]),
                                                       vertex_position(mesh, id[tri.edges[2]])));
        }
        diag = worst[1] > worst[0] ? 1 : 0;
      }
      for (int i = 0; i < c.count; ++i) {
        const TetTriangle& tri = c.tri[diag][i];
        out.put(id[tri.edges[0]], id[tri.edges[1]], id[tri.edges[2]], tri.group);
      }
    });
  }

  const TetLattice& lat_;
  const T* data_;
  const std::int64_t X_, Y_, Z_;
  const Vec3 spacing_, origin_;
  const double iso_, gain_;
  const PlacementRule<Real> rule_;
  const bool normals_, face_groups_;
  const std::size_t types_;
  ProgressReporter progress_;
  ExtractStats* stats_;
  Buffer<std::uint64_t>* vertex_edges_;
  // The brick's place in the grid (engine/marching_tetrahedra.h): the global index of the
  // view's sample 0, the grid's samples, and the box's cells in view indices [lo, end).
  std::int64_t O_[3], G_[3], cell_lo_[3], cell_end_[3];
  StatsTally tally_;
  std::atomic<bool> has_nan_{false};
  Buffer<RowInfo> rows_;
  Buffer<std::uint32_t> counts_;  // per row and edge type: used active edges anchored there
  std::int64_t blocks_ = 0;       // blocks per row
  Buffer<std::uint8_t> block_flags_;  // per row and block: kSomeBelow | kSomeAbove | kSomeNaN
  Buffer<std::uint64_t> vertex_base_, triangle_base_;
};

template <class T>
Mesh run_kernel(const VolumeView& v, const MarchingTetrahedraParams& p) {
  return Kernel<T>(v, p).run();
}

// The whole-grid defaults, and the check that a brick's view holds its box and halo.
MarchingTetrahedraParams resolve_box(const VolumeView& volume, const MarchingTetrahedraParams& in) {
  return resolve_kernel_box(volume, in, placement_halo(in.cut, in.normals, in.cell));
}

}  // namespace

Mesh marching_tetrahedra(const VolumeView& volume, const MarchingTetrahedraParams& params) {
  volume.validate();
  if (volume.dims[0] < 2 || volume.dims[1] < 2 || volume.dims[2] < 2) return Mesh{};  // no cells
  if (volume.dims[0] > std::numeric_limits<std::int32_t>::max())
    throw Error(ErrorCode::Unsupported, "volumes wider than 2^31 samples in x are not supported");
  const MarchingTetrahedraParams resolved = resolve_box(volume, params);
  return with_voxel_type(volume.type, [&](auto tag) { return run_kernel<voxel_of<decltype(tag)>>(volume, resolved); });
}

}  // namespace eg
