#include "engine/marching_cubes.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <tuple>
#include <limits>
#include <memory>
#include <mutex>
#include <type_traits>
#include <vector>

#include "engine/box_rows.h"
#include "engine/case_polygons.h"
#include "engine/cube.h"
#include "engine/dynamic_triangulation.h"
#include "engine/edge_groups.h"
#include "engine/kernel_box.h"
#include "engine/point_batch.h"
#include "engine/quality.h"
#include "engine/row_cache.h"
#include "engine/cut_policy.h"
#include "engine/voxel_dispatch.h"
#include "engine/progress.h"
#include "engine/row_passes.h"
#include "engine/vertex_placement.h"

namespace eg {
namespace {


// `value < iso` evaluated in the voxel's own type, so the classify loop vectorizes and
// the result is exactly that of the comparison in double.
template <class T>
struct BelowTest {
  using Wide = std::conditional_t<std::is_integral_v<T>, std::conditional_t<(sizeof(T) < 4), std::int32_t, std::int64_t>, T>;
  Wide threshold;

  explicit BelowTest(double iso) {
    if constexpr (std::is_integral_v<T>) {
      // v < iso  <=>  v < ceil(iso) for integers; clamp into the type's range.
      const double lo = double(std::numeric_limits<T>::min()), hi = double(std::numeric_limits<T>::max()) + 1.0;
      threshold = Wide(std::clamp(std::ceil(iso), lo, hi));
    } else if constexpr (std::is_same_v<T, float>) {
      // The smallest float >= iso: for float v, v < iso <=> v < that float.
      float f = static_cast<float>(iso);
      if (double(f) < iso) f = std::nextafter(f, std::numeric_limits<float>::infinity());
      threshold = f;
    } else {
      threshold = iso;
    }
  }
  std::uint8_t operator()(T v) const {
    if constexpr (std::is_integral_v<T>) {
      return static_cast<std::uint8_t>(Wide(v) < threshold);
    } else {
      return static_cast<std::uint8_t>((v < threshold) | ((v != v) << 1));
    }
  }
};

// Asks for the cache line at p ahead of its use. Not __builtin_prefetch alone: GCC sees
// no side effect in it, takes a function that only prefetches for a pure one and deletes
// the calls (-fipa-pure-const).
inline void prefetch_line(const void* p) {
#if defined(__x86_64__) && defined(__GNUC__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p, 0, 2);
#endif
}

// kFrameAxis[a][c]: the grid axis of component c of an edge along a (engine/vertex_placement.h).
inline constexpr int kFrameAxis[3][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}};

// Polygons of one size waiting for the dynamic table's choice (emit_dynamic).
struct PolygonWork {
  static constexpr std::size_t kCapacity = 128;
  PolygonBatch<kCapacity> batch;
  std::uint32_t vertex[kCapacity][CaseTable::kMaxPolygonSize];
  const CaseTable::Polygon* polygon[kCapacity];
  std::size_t slot[kCapacity];  // first triangle of each
  std::uint64_t cell[kCapacity];  // global id of each one's cell
};

// Per-task scratch: the states of up to four sample rows (never the whole volume) and the
// cell cases of one row. Rows are padded to whole words of state bits.
struct Scratch {
  explicit Scratch(std::int64_t X)
      : stride(padded(X)), states(4 * stride), cases(std::size_t(X)), edges(3 * std::size_t(X)),
        pending(3 * std::size_t(X + 1)) {}
  static std::size_t padded(std::int64_t X) { return std::size_t((X + 63) & ~std::int64_t(63)); }
  std::size_t stride;
  Buffer<std::uint8_t> states;
  Buffer<std::uint8_t> cases;
  Buffer<std::int32_t> edges;  // x of the active edges of a row, per axis (X each)
  Buffer<std::int32_t> pending;     // per cache row (X + 1 each: room for a discarded append): the points to fill (fill_points)
  // The gradients (and the warp) of the sample rows the vertex pass reads
  // (engine/row_cache.h), in the placement precision, made on first use.
  std::unique_ptr<RowCache<float>> float_rows;
  std::unique_ptr<RowCache<double>> double_rows;
  template <class Real>
  RowCache<Real>& row_cache(int arrays) {
    auto& c = [&]() -> std::unique_ptr<RowCache<Real>>& {
      if constexpr (std::is_same_v<Real, float>) return float_rows;
      else return double_rows;
    }();
    if (!c) c = std::make_unique<RowCache<Real>>(stride, arrays);
    return *c;
  }
  // One batch of grid points (engine/point_batch.h), made on first use.
  std::unique_ptr<PointBatch<float>> float_points;
  std::unique_ptr<PointBatch<double>> double_points;
  template <class Real>
  PointBatch<Real>& points() {
    auto& p = [&]() -> std::unique_ptr<PointBatch<Real>>& {
      if constexpr (std::is_same_v<Real, float>) return float_points;
      else return double_points;
    }();
    if (!p) p = std::make_unique<PointBatch<Real>>();
    return *p;
  }
  // One batch of edges to place (engine/vertex_placement.h), made on first use.
  std::unique_ptr<EdgeBatch<float>> float_batch;
  std::unique_ptr<EdgeBatch<double>> double_batch;
  // Polygons of 4 to 7 corners waiting for the dynamic table's choice, made on first use.
  std::array<std::unique_ptr<PolygonWork>, 4> polygons;
  PolygonWork& polygon_work(int n) {
    auto& w = polygons[std::size_t(n - 4)];
    if (!w) {
      w = std::make_unique<PolygonWork>();
      w->batch.n = n;
    }
    return *w;
  }
  std::vector<std::uint64_t> bad;  // cells holding a triangle below the repair threshold
  // Lone triangles waiting for their radius ratio (the bad-cell test), made on first use.
  std::unique_ptr<TriangleRatioBatch<128>> lone;
  TriangleRatioBatch<128>& lone_triangles() {
    if (!lone) lone = std::make_unique<TriangleRatioBatch<128>>();
    return *lone;
  }
  std::size_t batch_id[EdgeBatch<double>::kSize];  // vertex id of each batch entry
  std::array<std::int32_t, 4> batch_edge[EdgeBatch<double>::kSize];  // box x, y, z and axis
  template <class Real>
  EdgeBatch<Real>& batch() {
    if constexpr (std::is_same_v<Real, float>) {
      if (!float_batch) float_batch = std::make_unique<EdgeBatch<float>>();
      return *float_batch;
    } else {
      if (!double_batch) double_batch = std::make_unique<EdgeBatch<double>>();
      return *double_batch;
    }
  }
  ExtractStats tally;  // this task's share of the guard statistics
  std::uint8_t* row(int k, std::int64_t /*X*/) { return states.data() + std::size_t(k) * stride; }
};

// The samples of the view, addressed by global grid index (the Field of
// engine/vertex_placement.h).
template <class T>
struct ViewField {
  const T* data;
  Dims local, offset, grid;
  Vec3 spacing_, origin_;
  double value(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return double(data[(x - offset[0]) + local[0] * ((y - offset[1]) + local[1] * (z - offset[2]))]);
  }
  Dims dims() const { return grid; }
  Vec3 spacing() const { return spacing_; }
  Vec3 origin() const { return origin_; }
};

// The kernel over the cells of one box of samples (the whole view, or a brick of it).
template <class T>
class Kernel {
  using Real = PlacementReal<T>;

 public:
  Kernel(const VolumeView& v, const MarchingCubesParams& p)
      : data_(static_cast<const T*>(v.data) + (p.box_lo[0] - p.offset[0]) +
              v.dims[0] * ((p.box_lo[1] - p.offset[1]) + v.dims[1] * (p.box_lo[2] - p.offset[2]))),
        X_(p.box_hi[0] - p.box_lo[0] + 1), Y_(p.box_hi[1] - p.box_lo[1] + 1), Z_(p.box_hi[2] - p.box_lo[2] + 1),
        row_stride_(v.dims[0]), plane_stride_(v.dims[0] * v.dims[1]),
        field_{static_cast<const T*>(v.data), v.dims, p.offset, p.grid, v.spacing, v.origin},
        box_lo_(p.box_lo), vertex_edges_(p.vertex_edges), triangle_cells_(p.triangle_cells),
        iso_(p.isovalue), below_(p.isovalue), normals_(p.normals), face_groups_(p.face_groups), cut_(p.cut), rule_(p.cut),
        warp_(warp_constants<Real>(p.cut, v.spacing, p.isovalue)), spacing_(v.spacing), origin_(v.origin),
        moves_(p.cut.gain > 0 || p.cut.macet != Macet::None),
        table_(p.table ? *p.table : classic_case_table()),
        progress_(p.progress, 4.0 * double(Y_ * Z_)), stats_(p.stats), bad_cells_(p.bad_cells),
        bad_threshold_(float(p.bad_threshold)), rows_out_(p.rows_out) {}

  Mesh run() {
    const std::int64_t rows = Y_ * Z_;
    box_->X = X_, box_->Y = Y_, box_->Z = Z_;
    rows_.resize(std::size_t(rows));
    bits_.resize(rows, X_, !std::is_integral_v<T>);
    for_rows(rows, [&](std::int64_t r, Scratch& s) { classify_row(r, s); });
    for_rows(rows, [&](std::int64_t r, Scratch& s) { count_row(r, s); });
    const auto [vertices, triangles] = prefix_sums();
    Mesh mesh = allocate_mesh(vertices, triangles, normals_, face_groups_);
    if (vertex_edges_) vertex_edges_->resize(vertices);
    if (triangle_cells_) triangle_cells_->resize(triangles);
    // In tiles (engine/row_cache.h), so that each sample row's gradients and warp are
    // made once; the vertices' ids are fixed by their rows, so the order does not matter.
    for_rows(
        rows,
        [&](std::int64_t o, Scratch& s) {
          if (o + kPrefetchRows < rows) prefetch_samples(tile_row(o + kPrefetchRows, Y_, Z_));
          place_vertices(tile_row(o, Y_, Z_), s, mesh);
        },
        [&](Scratch& s) { place_batch(s, mesh); }, 8 * kTileRows);
    for_rows(rows, [&](std::int64_t r, Scratch& s) { emit_triangles(r, s, mesh); }, [&](Scratch& s) {
      flush_all_polygons(s, mesh);
      rate_lone_triangles(s);
      keep_bad_cells(s);
    });
    // An active edge all of whose cells touch a NaN got a vertex that no triangle uses.
    if (has_nan_ && !rows_out_) compact_unreferenced(mesh, vertex_edges_);
    if (bad_cells_) {
      std::sort(bad_.begin(), bad_.end());
      bad_.erase(std::unique(bad_.begin(), bad_.end()), bad_.end());
      bad_cells_->assign(bad_.begin(), bad_.end());
    }
    if (rows_out_) *rows_out_ = box_;
    progress_.finish();
    if (stats_) *stats_ = tally_.total();
    return mesh;
  }

 private:
  // Runs body over the rows in parallel tasks; finish(scratch) ends each task.
  // At least min_grain rows per task.
  template <class F, class Finish>
  void for_rows(std::int64_t rows, const F& body, const Finish& finish, std::int64_t min_grain = 1) {
    // Enough samples per task to amortise scheduling, few enough to balance.
    for_each_row(rows, std::max(min_grain, 16384 / X_), progress_, [&] { return Scratch(X_); }, body, [&](Scratch& s) {
      finish(s);
      tally_.add(s.tally);
    });
  }
  template <class F>
  void for_rows(std::int64_t rows, const F& body) {
    for_rows(rows, body, [](Scratch&) {});
  }

  const T* values(std::int64_t row) const {
    if (contiguous_) return data_ + row * X_;  // the whole view: no division per row
    return data_ + (row % Y_) * row_stride_ + (row / Y_) * plane_stride_;
  }

  // States of the samples [first, last] of a row (vectorizes: one compare per sample).
  void classify(std::int64_t row, std::int64_t first, std::int64_t last, std::uint8_t* out) const {
    const T* v = values(row);
    for (std::int64_t x = first; x <= last; ++x) out[x] = below_(v[x]);
  }

  // First x in [from, X-1) with s[x] != s[x+1], or X-1; compares eight at a time.
  std::int64_t first_change(const std::uint8_t* s) const {
    std::int64_t x = 0;
    for (; x + 9 <= X_; x += 8) {
      std::uint64_t a, b;
      std::memcpy(&a, s + x, 8);
      std::memcpy(&b, s + x + 1, 8);
      if (a != b) break;
    }
    while (x < X_ - 1 && s[x] == s[x + 1]) ++x;
    return x;
  }
  std::int64_t last_change(const std::uint8_t* s) const {
    std::int64_t x = X_ - 1;  // answer: largest x with s[x-1] != s[x]
    for (; x - 8 >= 1; x -= 8) {
      std::uint64_t a, b;
      std::memcpy(&a, s + x - 8, 8);
      std::memcpy(&b, s + x - 7, 8);
      if (a != b) break;
    }
    while (s[x - 1] == s[x]) --x;
    return x;
  }

  // Pass 1: trim range and active x-edges of one row of samples.
  void classify_row(std::int64_t r, Scratch& scratch) {
    std::uint8_t* s = scratch.row(0, X_);
    classify(r, 0, X_ - 1, s);
    bits_.store(r, s, X_);
    RowInfo& info = rows_[std::size_t(r)];
    info.first = s[0];
    info.last = s[X_ - 1];
    if constexpr (!std::is_integral_v<T>) {
      std::uint8_t any = 0;
      for (std::int64_t x = 0; x < X_; ++x) any |= s[x];
      info.has_nan = (any & kNaN) != 0;
      if (info.has_nan) has_nan_.store(true, std::memory_order_relaxed);
    }
    const std::int64_t lo = first_change(s);
    if (lo == X_ - 1) {
      info.lo = std::int32_t(X_ - 1);
      info.hi = 0;
      return;
    }
    const std::int64_t hi = last_change(s);
    std::uint32_t n = 0;
    for (std::int64_t x = lo; x < hi; ++x) n += active(s[x], s[x + 1]);
    info.lo = std::int32_t(lo);
    info.hi = std::int32_t(hi);
    info.nx = n;
  }

  Neighbourhood span_of(std::int64_t r) const { return box_->neighbourhood(r); }
  // The neighbourhood of row r with its states loaded into scratch rows 0..3 (none for a
  // cell row on the box's last y or z layer when only cells are wanted).
  Neighbourhood load(std::int64_t r, Scratch& scratch, bool cells_only) const {
    Neighbourhood n = box_->neighbourhood(r);
    if (cells_only && !(n.has_y && n.has_z)) {
      n.first = 0, n.last = -1;
      return n;
    }
    std::uint8_t* const states[4] = {scratch.row(0, X_), scratch.row(1, X_), scratch.row(2, X_), scratch.row(3, X_)};
    box_->load_states(n, states);
    return n;
  }
  bool any_nan(const Neighbourhood& n) const {
    if constexpr (std::is_integral_v<T>) return false;
    return box_->any_nan(n);
  }
  void cell_cases(const Neighbourhood& n, Scratch& scratch) const {
    const std::uint8_t* const states[4] = {scratch.row(0, X_), scratch.row(1, X_), scratch.row(2, X_), scratch.row(3, X_)};
    box_->cell_cases(n, states, scratch.cases.data());
  }

  std::uint32_t count_pair(const std::uint8_t* a, const std::uint8_t* b, std::int64_t first, std::int64_t last) const {
    std::uint32_t n = 0;
    for (std::int64_t x = first; x <= last; ++x) n += active(a[x], b[x]);
    return n;
  }

  // Pass 2: active y- and z-edges of a sample row and triangles of its cell row.
  void count_row(std::int64_t r, Scratch& scratch) {
    const Neighbourhood n = load(r, scratch, false);
    if (n.first > n.last) return;
    RowInfo& info = rows_[std::size_t(r)];
    const std::uint8_t* s0 = scratch.row(0, X_);
    if (n.has_y) info.ny = count_pair(s0, scratch.row(1, X_), n.first, n.last);
    if (n.has_z) info.nz = count_pair(s0, scratch.row(2, X_), n.first, n.last);
    if (!(n.has_y && n.has_z)) return;
    cell_cases(n, scratch);
    info.triangles = row_triangles(scratch.cases.data(), n.first, n.last);
  }

  // The triangles of the cells [first, last) of a row with these cases. Eight cells at a
  // time are skipped when none is cut (every case 0 or 255: each byte its low bit times
  // 0xff), which most cells of a sparse surface are: the table lookups were a tenth of
  // plain mode on a 256^3 gyroid (`perf`).
  std::uint32_t row_triangles(const std::uint8_t* cases, std::int64_t first, std::int64_t last) const {
    std::uint32_t t = 0;
    std::int64_t x = first;
    for (; x + 8 <= last; x += 8) {
      std::uint64_t w;
      std::memcpy(&w, cases + x, 8);
      if ((w & 0x0101010101010101ull) * 0xff == w) continue;
      for (int k = 0; k < 8; ++k) t += table_.triangle_count[cases[x + k]];
    }
    for (; x < last; ++x) t += table_.triangle_count[cases[x]];
    return t;
  }

  // Pass 3: offsets (engine/row_passes.h).
  std::pair<std::size_t, std::size_t> prefix_sums() {
    return row_offsets(
        rows_.size(), [&](std::size_t r) { return std::uint64_t(rows_[r].nx) + rows_[r].ny + rows_[r].nz; },
        [&](std::size_t r) { return std::uint64_t(rows_[r].triangles); }, vertex_base_, triangle_base_);
  }

  // The samples of a row of the view, by global x: row (gy, gz) of the grid.
  const T* view_row(std::int64_t gy, std::int64_t gz) const {
    return field_.data - field_.offset[0] + field_.local[0] * ((gy - field_.offset[1]) + field_.local[1] * (gz - field_.offset[2]));
  }

  // What gather_point reads of one row at global (gy, gz), found once per row: its
  // samples and its y and z neighbour rows (a missing one, on the grid boundary, given as
  // the row itself), all indexed by box x, and which y and z neighbours its points have
  // (engine/point_batch.h's neighbour_bits: off where the row lies on a grid face).
  struct RowSamples {
    const T *row, *ym, *yp, *zm, *zp;
    std::int32_t neighbours;
  };
  RowSamples row_samples(std::int64_t gy, std::int64_t gz) const {
    const Dims& n = field_.grid;
    const std::int64_t bx = box_lo_[0];
    const bool has[4] = {gy > 0, gy + 1 < n[1], gz > 0, gz + 1 < n[2]};
    return RowSamples{view_row(gy, gz) + bx,
                      view_row(has[0] ? gy - 1 : gy, gz) + bx,
                      view_row(has[1] ? gy + 1 : gy, gz) + bx,
                      view_row(gy, has[2] ? gz - 1 : gz) + bx,
                      view_row(gy, has[3] ? gz + 1 : gz) + bx,
                      neighbour_bits(has[0], has[1], 1) | neighbour_bits(has[2], has[3], 2)};
  }

  // Pass 4: one vertex per active edge whose lower end is in row r: the edges from the
  // state bits, their samples and gradients from rows of the view, into the task's batch
  // (engine/vertex_placement.h), which is placed and written whenever it fills up and
  // when the task ends (place_batch).
  void place_vertices(std::int64_t r, Scratch& scratch, Mesh& mesh) const {
    const RowInfo& info = rows_[std::size_t(r)];
    if (info.nx + info.ny + info.nz == 0) return;
    const Neighbourhood n = span_of(r);
    const std::int64_t y = r % Y_, z = r / Y_;
    const std::int64_t gy = box_lo_[1] + y, gz = box_lo_[2] + z;
    const bool gradients = rule_.needs_gradients(normals_);
    // The gradients of the edges' ends and, under the warp, their warp (fill_points),
    // in the row and its y+1 and z+1 rows (k = 0, 1,
    // 2), each grid point's made once for all its edges (engine/row_cache.h).
    const bool warp = cut_.macet == Macet::Warp;
    RowCache<Real>* cache = gradients ? &scratch.row_cache<Real>(warp ? 8 : 3) : nullptr;
    const std::size_t width = cache ? cache->arrays() : 0;  // values per cached point
    typename RowCache<Real>::Row cached[3] = {};  // k: 0 own, 1 y+1, 2 z+1
    for (int k = 0; cache && k < 3; ++k)
      if (k == 0 || (k == 1 ? n.has_y : n.has_z)) cached[k] = cache->row(gy + (k == 1), gz + (k == 2));
    auto warp_at = [&](const Real* row, std::int64_t x) {
      const Real* p = row + std::size_t(x) * width;
      const auto at = [&](int a) { return p[a]; };
      return WarpPoint<Real>{at(3), at(4), {at(5), at(6), at(7)}};
    };
    std::size_t id = vertex_base_[std::size_t(r)];
    const T* row0 = view_row(gy, gz) + box_lo_[0];
    EdgeBatch<Real>& b = scratch.batch<Real>();
    const bool projection = cut_.macet == Macet::Projection;
    // The edges of the three axes, first all of them (their ends' points are filled
    // together: fill_points).
    std::int32_t* lists[3];
    std::size_t counts[3] = {0, 0, 0};
    for (int axis = 0; axis < 3; ++axis) {
      std::int32_t* xs = lists[axis] = scratch.edges.data() + std::size_t(axis) * std::size_t(X_);
      if ((axis == 1 && !n.has_y) || (axis == 2 && !n.has_z)) continue;
      counts[axis] = axis == 0 ? bits_.active_x(r, info.lo, info.hi, xs)
                               : bits_.active_between(r, axis == 1 ? r + 1 : r + Y_, n.first, n.last, xs);
    }
    if (cache) fill_points(gy, gz, lists, counts, cached, warp, width, scratch);
    for (int axis = 0; axis < 3; ++axis) {
      if (counts[axis] == 0) continue;
      const std::int32_t* xs = lists[axis];
      const std::size_t count = counts[axis];
      const T* row1 = axis == 0 ? row0 + 1 : (axis == 1 ? view_row(gy + 1, gz) : view_row(gy, gz + 1)) + box_lo_[0];
      const std::int64_t step = axis == 0 ? 1 : 0;  // the upper end's gradient row and x
      const int k1 = axis == 0 ? 0 : axis;
      if (linear_) {  // plain cut points: no batch (the same arithmetic as place_edges)
        const double by = origin_[1] + double(gy) * spacing_[1], bz = origin_[2] + double(gz) * spacing_[2];
        const Real ha = Real(spacing_[axis]);
        for (std::size_t e = 0; e < count; ++e, ++id) {
          const std::int64_t x = xs[e];
          const Real t = plain_cut(Real(row0[x]), Real(row1[x]), Real(iso_));
          double pos[3] = {origin_[0] + double(box_lo_[0] + x) * spacing_[0], by, bz};
          for (int a = 0; a < 3; ++a) pos[a] += a == axis ? double(t * ha) : 0.0;
          float* out = mesh.positions.data() + 3 * id;
          for (int a = 0; a < 3; ++a) out[a] = float(pos[a]);
          if (vertex_edges_) (*vertex_edges_)[id] = edge_key(field_.grid, box_lo_[0] + x, gy, gz, axis);
        }
        continue;
      }
      for (std::size_t e = 0; e < count; ++e, ++id) {
        const std::int64_t x = xs[e];
        const std::size_t i = b.count++;
        b.f0[i] = Real(row0[x]);
        b.f1[i] = Real(row1[x]);
        if (gradients) {
          const Real* p0 = cached[0].values;
          const Real* p1 = cached[k1].values;
          for (int c = 0; c < 3 && (normals_ || !warp); ++c) {  // the warp's cut reads no gradient
            const int a = (axis + c) % 3;
            b.g0[c][i] = p0[std::size_t(x) * width + std::size_t(a)];
            b.g1[c][i] = p1[std::size_t(x + step) * width + std::size_t(a)];
          }
          if (warp) b.set_warp(i, warp_at(p0, x), warp_at(p1, x + step), axis);
        }
        if (projection) {
          const std::int64_t p[3] = {box_lo_[0] + x, gy, gz};
          b.set_frame(i, edge_frame<Real>(spacing_, field_.grid, p, axis), axis);
        } else {
          for (int c = 0; c < 3; ++c) b.h[c][i] = Real(spacing_[kFrameAxis[axis][c]]);
        }
        scratch.batch_id[i] = id;
        scratch.batch_edge[i] = {std::int32_t(x), std::int32_t(y), std::int32_t(z), std::int32_t(axis)};
        if (b.count == EdgeBatch<Real>::kSize) place_batch(scratch, mesh);
      }
    }
  }

  // The gradients and warp of every point of the row (gy, gz) and its y+1 and z+1 rows
  // (cached[0..2]) that an edge of the row reads (x of the three axes' edges: xs[0..2])
  // and no earlier row filled: first the list of them per row, then all of them in
  // batches (engine/point_batch.h): gathered, computed in one vectorized loop,
  // scattered into the cache rows (per point, values 0-2 the gradient, 3 the deficit, 4
  // the gradient's length, 5-7 the move). Filling each point as its first edge asked for it
  // left its long chain of divisions and square roots unoverlapped.
  void fill_points(std::int64_t gy, std::int64_t gz, std::int32_t* const (&xs)[3], const std::size_t (&counts)[3],
                   typename RowCache<Real>::Row (&cached)[3], bool warp, std::size_t width, Scratch& scratch) const {
    std::int32_t* pending[3] = {scratch.pending.data(), scratch.pending.data() + (X_ + 1), scratch.pending.data() + 2 * (X_ + 1)};
    std::size_t np[3] = {0, 0, 0};
    auto claim = [&](int k, std::int32_t x) {  // appends x, kept when fresh: no branch
      pending[k][np[k]] = x;
      np[k] += cached[k].claim(x);
    };
    for (std::size_t e = 0; e < counts[0]; ++e) claim(0, xs[0][e]), claim(0, xs[0][e] + 1);
    for (std::size_t e = 0; e < counts[1]; ++e) claim(0, xs[1][e]), claim(1, xs[1][e]);
    for (std::size_t e = 0; e < counts[2]; ++e) claim(0, xs[2][e]), claim(2, xs[2][e]);
    // The three rows' points share batches (a row alone often has a few).
    PointBatch<Real>& b = scratch.points<Real>();
    std::int32_t x_of[PointBatch<Real>::kSize];
    std::uint8_t row_of[PointBatch<Real>::kSize];
    b.count = 0;
    auto flush = [&] {
      place_point_batch(b, warp_h_, warp, warp_);
      for (std::size_t i = 0; i < b.count; ++i) {
        Real* out = cached[row_of[i]].values + std::size_t(x_of[i]) * width;
        for (int a = 0; a < 3; ++a) out[a] = b.gradient[a][i];
        if (!warp) continue;
        out[3] = b.sigma[i];
        out[4] = b.length[i];
        for (int a = 0; a < 3; ++a) out[5 + a] = b.move[a][i];
      }
      b.count = 0;
    };
    for (int k = 0; k < 3; ++k) {
      if (np[k] == 0) continue;
      const RowSamples rs = row_samples(gy + (k == 1), gz + (k == 2));
      for (std::size_t j = 0; j < np[k]; ++j) {
        const std::size_t i = b.count++;
        x_of[i] = pending[k][j], row_of[i] = std::uint8_t(k);
        gather_point(rs, pending[k][j], b, i);
        if (b.count == PointBatch<Real>::kSize) flush();
      }
    }
    if (b.count) flush();
  }

  // The samples of the point at box x of a row, into entry i of a point batch: its value,
  // its six neighbours (a missing one, on the grid boundary, given as the point itself)
  // and which of them exist.
  void gather_point(const RowSamples& r, std::int64_t x, PointBatch<Real>& b, std::size_t i) const {
    const std::int64_t g = box_lo_[0] + x;
    const bool has_xm = g > 0, has_xp = g + 1 < field_.grid[0];
    b.v[i] = Real(r.row[x]);
    b.nb[0][i] = Real(r.row[has_xm ? x - 1 : x]), b.nb[1][i] = Real(r.row[has_xp ? x + 1 : x]);
    b.nb[2][i] = Real(r.ym[x]), b.nb[3][i] = Real(r.yp[x]);
    b.nb[4][i] = Real(r.zm[x]), b.nb[5][i] = Real(r.zp[x]);
    b.neighbours[i] = r.neighbours | neighbour_bits(has_xm, has_xp, 0);
  }

  // The vertex pass reads the samples of a row and of its y+1 and z+1 rows (and, for
  // gradients, their axis neighbours' rows), last read by the classification, at its
  // edges: in a large volume, loads from memory that the hardware prefetchers do not
  // foresee (the tile walk jumps a slice every few rows). They were two thirds of plain
  // mode's vertex pass on a 256^3 float sphere (`perf`). So the pass asks for the samples
  // of the row kPrefetchRows ahead over its active span, into the first-level cache.
  static constexpr std::int64_t kPrefetchRows = 2 * kTileRows;
  void prefetch_samples(std::int64_t r) const {
    const RowInfo& info = rows_[std::size_t(r)];
    if (info.nx + info.ny + info.nz == 0) return;
    const Neighbourhood n = span_of(r);
    const std::int64_t gy = box_lo_[1] + r % Y_, gz = box_lo_[2] + r / Y_;
    const std::int64_t first = std::max<std::int64_t>(n.first - 1, 0), last = std::min<std::int64_t>(n.last + 1, X_ - 1);
    auto fetch = [&](std::int64_t dy, std::int64_t dz) {
      const std::int64_t y = gy + dy, z = gz + dz;
      if (y < field_.offset[1] || y >= field_.offset[1] + field_.local[1] || z < field_.offset[2] ||
          z >= field_.offset[2] + field_.local[2])
        return;
      const T* row = view_row(y, z) + box_lo_[0];
      const char* a = reinterpret_cast<const char*>(row + first);
      const char* b = reinterpret_cast<const char*>(row + last);
      for (const char* p = a; p <= b; p += 64) prefetch_line(p);
      prefetch_line(b);
    };
    fetch(0, 0), fetch(1, 0), fetch(0, 1);
    if (!rule_.needs_gradients(normals_)) return;
    // The rows the gradients of those three rows read that earlier rows of the walk
    // have not (the others are in the cache already).
    fetch(0, 2), fetch(1, 1), fetch(-1, 1), fetch(-1, 0), fetch(2, 0);
  }

  // Places the task's batch of edges and writes their vertices (positions in world
  // units: origin + p * spacing + the offset, in double, then float).
  void place_batch(Scratch& scratch, Mesh& mesh) const {
    EdgeBatch<Real>& b = scratch.batch<Real>();
    if (b.count == 0) return;
    if (cut_.macet == Macet::Transform) {
      for (std::size_t i = 0; i < b.count; ++i) {
        const auto& e = scratch.batch_edge[i];
        write_transformed(mesh, scratch.batch_id[i], e[0], e[1], e[2], e[3], scratch.tally);
      }
      b.count = 0;
      return;
    }
    place_edge_batch(b, Real(iso_), rule_, normals_, stats_ != nullptr);
    for (std::size_t i = 0; i < b.count; ++i) {
      const auto& e = scratch.batch_edge[i];
      const std::size_t id = scratch.batch_id[i];
      const int axis = e[3];
      const std::int64_t p[3] = {box_lo_[0] + e[0], box_lo_[1] + e[1], box_lo_[2] + e[2]};
      float* out = mesh.positions.data() + 3 * id;
      for (int c = 0; c < 3; ++c) {
        const int a = kFrameAxis[axis][c];
        out[a] = float(origin_[a] + double(p[a]) * spacing_[a] + double(b.offset[c][i]));
      }
      if (normals_) {
        float* nout = mesh.normals.data() + 3 * id;
        for (int c = 0; c < 3; ++c) nout[kFrameAxis[axis][c]] = float(b.normal[c][i]);
      }
      if (vertex_edges_) (*vertex_edges_)[id] = edge_key(field_.grid, p[0], p[1], p[2], axis);
      if (stats_ && (moves_ || b.flat[i] || b.shortened[i])) {
        ExtractStats shared;
        tally_vertex(b, i, moves_, counted(e[0], e[1], e[2], axis) ? scratch.tally : shared);
      }
    }
    b.count = 0;
  }

  // Whether the vertex of an edge counts in this box's statistics: an edge on the box's
  // lower faces belongs to an earlier brick too, and only the first brick that has it
  // counts it, so bricked statistics equal the whole grid's.
  bool counted(std::int64_t x, std::int64_t y, std::int64_t z, int axis) const {
    return (axis == 1 || y > 0 || box_lo_[1] == 0) && (axis == 2 || z > 0 || box_lo_[2] == 0) &&
           (axis == 0 || x > 0 || box_lo_[0] == 0);
  }

  // The vertex of an edge under Macet::Transform: the double path on the field
  // (engine/vertex_placement.h).
  void write_transformed(Mesh& mesh, std::size_t id, std::int64_t x, std::int64_t y, std::int64_t z, int axis,
                         ExtractStats& tally) const {
    const std::int64_t p[3] = {box_lo_[0] + x, box_lo_[1] + y, box_lo_[2] + z};
    ExtractStats shared;
    const PlacedVertex v = place_vertex(field_, p, axis, iso_, rule_, normals_, moves_, counted(x, y, z, axis) ? tally : shared);
    float* out = mesh.positions.data() + 3 * id;
    for (int a = 0; a < 3; ++a) out[a] = float(v.position[a]);
    if (normals_) {
      float* nout = mesh.normals.data() + 3 * id;
      for (int a = 0; a < 3; ++a) nout[a] = float(v.normal[a]);
    }
    if (vertex_edges_) (*vertex_edges_)[id] = edge_key(field_.grid, p[0], p[1], p[2], axis);
  }

  // Pass 5: triangles of the cell row whose lower sample row is r. Running counters
  // give the vertex id of every edge of the current cell (Flying Edges' edge uses).
  void emit_triangles(std::int64_t r, Scratch& scratch, Mesh& mesh) const {
    if (rows_[std::size_t(r)].triangles == 0) return;
    const Neighbourhood n = load(r, scratch, true);
    cell_cases(n, scratch);
    const std::uint8_t *s0 = scratch.row(0, X_), *s1 = scratch.row(1, X_), *s2 = scratch.row(2, X_), *s3 = scratch.row(3, X_);
    const std::int64_t* cr = n.rows.data();
    auto x_base = [&](std::int64_t row) { return std::uint32_t(vertex_base_[std::size_t(row)]); };
    auto y_base = [&](std::int64_t row) { return std::uint32_t(vertex_base_[std::size_t(row)] + rows_[std::size_t(row)].nx); };
    auto z_base = [&](std::int64_t row) {
      return std::uint32_t(vertex_base_[std::size_t(row)] + rows_[std::size_t(row)].nx + rows_[std::size_t(row)].ny);
    };
    // x-edges of the four rows (cube edges 0, 2, 4, 6); y-edges at x of rows 0 and 2
    // (edges 3, 7); z-edges at x of rows 0 and 1 (edges 8, 11).
    std::uint32_t ex0 = x_base(cr[0]), ex1 = x_base(cr[1]), ex2 = x_base(cr[2]), ex3 = x_base(cr[3]);
    std::uint32_t ey0 = y_base(cr[0]), ey2 = y_base(cr[2]);
    std::uint32_t ez0 = z_base(cr[0]), ez1 = z_base(cr[1]);
    const std::size_t first = triangle_base_[std::size_t(r)];
    TriangleWriter out{mesh.triangles.data() + 3 * first, face_groups_ ? mesh.face_groups.data() + first : nullptr,
                       triangle_cells_ ? triangle_cells_->data() + first : nullptr, 0, first};
    const std::uint64_t cell_row = linear_index(field_.grid, box_lo_[0], box_lo_[1] + r % Y_, box_lo_[2] + r / Y_);
    const bool nan_rows = any_nan(n);
    for (std::int64_t x = n.first; x < n.last; ++x) {
      const int c = scratch.cases[x];
      std::uint16_t edges;
      if (nan_rows) {
        edges = nan_cell_edges(s0, s1, s2, s3, x);  // exact, also for cells touching a NaN
      } else {
        if (c == 0 || c == 255) continue;  // no active edge: counters stay
        edges = kActiveEdges[c];
      }
      if (c != 0) {
        out.cell = cell_row + std::uint64_t(x);
        std::uint32_t id[12];
        id[0] = ex0, id[2] = ex1, id[4] = ex2, id[6] = ex3;
        id[3] = ey0, id[7] = ey2, id[8] = ez0, id[11] = ez1;
        id[1] = ey0 + ((edges >> 3) & 1);
        id[5] = ey2 + ((edges >> 7) & 1);
        id[9] = ez0 + ((edges >> 8) & 1);
        id[10] = ez1 + ((edges >> 11) & 1);
        if (table_.dynamic)
          emit_dynamic(c, id, mesh, out, scratch);
        else
          emit_fixed(c, id, out, mesh, scratch);
      }
      ex0 += edges & 1;
      ex1 += (edges >> 2) & 1;
      ex2 += (edges >> 4) & 1;
      ex3 += (edges >> 6) & 1;
      ey0 += (edges >> 3) & 1;
      ey2 += (edges >> 7) & 1;
      ez0 += (edges >> 8) & 1;
      ez1 += (edges >> 11) & 1;
    }
  }

  struct TriangleWriter {
    std::uint32_t* vertices;
    std::uint8_t* groups;   // null unless face groups were asked for
    std::uint64_t* cells;   // null unless triangle cells were asked for
    std::uint64_t cell = 0;  // global index of the current cell
    std::size_t next = 0;    // index of the next triangle in the mesh

    void put(std::uint32_t a, std::uint32_t b, std::uint32_t c, int group) {
      vertices[0] = a, vertices[1] = b, vertices[2] = c;
      vertices += 3;
      if (groups) *groups++ = std::uint8_t(group);
      if (cells) *cells++ = cell;
      ++next;
    }
    // Reserves `count` triangles, written later; returns the first one's index.
    std::size_t skip(int count) {
      vertices += 3 * count;
      if (groups) groups += count;
      for (int i = 0; cells && i < count; ++i) *cells++ = cell;
      const std::size_t first = next;
      next += std::size_t(count);
      return first;
    }
  };

  void emit_fixed(int c, const std::uint32_t (&id)[12], TriangleWriter& out, const Mesh& mesh, Scratch& scratch) const {
    const std::int8_t* tri = table_.triangles[c].data();
    for (int t = 0; t < table_.triangle_count[c]; ++t, tri += 3) {
      out.put(id[tri[0]], id[tri[1]], id[tri[2]], table_.groups[c][t]);
      if (bad_cells_) rate_later(id[tri[0]], id[tri[1]], id[tri[2]], out.cell, mesh, scratch);
    }
  }

  // Each polygon of four or more corners gets its triangulation by the dynamic table's
  // rule on the final vertex positions (engine/dynamic_triangulation.h): its slots are
  // kept, and the polygon waits in the task's batch for its size, which is chosen and
  // written when it fills up and when the task ends (flush_polygons). A triangle has no
  // choice and is written at once.
  void emit_dynamic(int c, const std::uint32_t (&id)[12], Mesh& mesh, TriangleWriter& out, Scratch& scratch) const {
    for (int i = 0; i < table_.polygon_count[c]; ++i) {
      const CaseTable::Polygon& poly = table_.polygons[c][i];
      if (poly.size == 3) {
        const std::uint32_t a = id[poly.edges[0]], b = id[poly.edges[1]], c3 = id[poly.edges[2]];
        out.put(a, b, c3, face_groups_ ? edge_group(poly.edges[0], poly.edges[1], poly.edges[2]) : 0);
        if (bad_cells_) rate_later(a, b, c3, out.cell, mesh, scratch);
        continue;
      }
      PolygonWork& work = scratch.polygon_work(poly.size);
      const std::size_t k = work.batch.count++;
      const float* positions = mesh.positions.data();
      for (int j = 0; j < poly.size; ++j) {
        const std::uint32_t v = id[poly.edges[j]];
        work.vertex[k][std::size_t(j)] = v;
        work.batch.x[j][k] = positions[3 * std::size_t(v)];
        work.batch.y[j][k] = positions[3 * std::size_t(v) + 1];
        work.batch.z[j][k] = positions[3 * std::size_t(v) + 2];
      }
      work.batch.legal[k] = poly.legal;
      work.polygon[k] = &poly;
      work.cell[k] = out.cell;
      work.slot[k] = out.skip(poly.size - 2);
      if (work.batch.count == PolygonWork::kCapacity) flush_polygons(work, mesh, scratch);
    }
  }

  // Chooses the waiting polygons' triangulations and writes their triangles. Once per
  // batch, and kept out of line: inlined into emit_triangles it slows the cell loop
  // (callgrind, gyroid 128^3: 4 M more instructions per extraction).
  [[gnu::noinline]] void flush_polygons(PolygonWork& work, Mesh& mesh, Scratch& scratch) const {
    if (work.batch.count == 0) return;
    choose_triangulations(work.batch);
    if (bad_cells_)
      for (std::size_t k = 0; k < work.batch.count; ++k)
        if (work.batch.worst[k] < bad_threshold_) scratch.bad.push_back(work.cell[k]);
    const TriangulationIndex& index = triangulation_index(work.batch.n);
    const int triangles = work.batch.n - 2;
    // The mesh's arrays are written only at these polygons' own slots.
    std::uint32_t* vertices = mesh.triangles.data();
    for (std::size_t k = 0; k < work.batch.count; ++k) {
      std::uint32_t* out = vertices + 3 * work.slot[k];
      const std::uint8_t* t = index.corners[work.batch.index[k]].data();
      for (int j = 0; j < 3 * triangles; ++j) out[j] = work.vertex[k][t[j]];
    }
    if (face_groups_)
      for (std::size_t k = 0; k < work.batch.count; ++k) {
        std::uint8_t* groups = mesh.face_groups.data() + work.slot[k];
        const std::int8_t* e = work.polygon[k]->edges.data();
        const std::uint8_t* t = index.corners[work.batch.index[k]].data();
        for (int i = 0; i < triangles; ++i, t += 3) groups[i] = std::uint8_t(edge_group(e[t[0]], e[t[1]], e[t[2]]));
      }
    work.batch.count = 0;
  }

  void flush_all_polygons(Scratch& scratch, Mesh& mesh) const {
    for (auto& work : scratch.polygons)
      if (work) flush_polygons(*work, mesh, scratch);
  }

  // Triangle (a, b, c) of `cell` waits in the task's batch for its radius ratio, as the
  // dynamic table rates triangles (float); the batch is rated when full and when the task
  // ends (rate_lone_triangles), and a triangle below the threshold lists its cell.
  void rate_later(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint64_t cell, const Mesh& mesh,
                  Scratch& scratch) const {
    if (scratch.lone_triangles().add(mesh.positions.data(), a, b, c, cell)) rate_lone_triangles(scratch);
  }
  void rate_lone_triangles(Scratch& scratch) const {
    if (!scratch.lone || scratch.lone->count == 0) return;
    TriangleRatioBatch<128>& t = *scratch.lone;
    t.rate();
    for (std::size_t i = 0; i < t.count; ++i)
      if (t.ratio[i] < bad_threshold_) scratch.bad.push_back(t.cell[i]);
    t.count = 0;
  }

  void keep_bad_cells(Scratch& scratch) {
    if (scratch.bad.empty()) return;
    std::lock_guard<std::mutex> lock(bad_mutex_);
    bad_.insert(bad_.end(), scratch.bad.begin(), scratch.bad.end());
    scratch.bad.clear();
  }

  // Active edges of a cell with a NaN corner: an edge with a NaN end is never active.
  static std::uint16_t nan_cell_edges(const std::uint8_t* s0, const std::uint8_t* s1, const std::uint8_t* s2,
                                      const std::uint8_t* s3, std::int64_t x) {
    const std::uint8_t corner[8] = {s0[x], s0[x + 1], s1[x + 1], s1[x], s2[x], s2[x + 1], s3[x + 1], s3[x]};
    std::uint16_t mask = 0;
    for (int e = 0; e < 12; ++e)
      if (active(corner[cube::kEdgeCorners[e][0]], corner[cube::kEdgeCorners[e][1]])) mask |= std::uint16_t(1u << e);
    return mask;
  }

  static constexpr std::array<std::uint16_t, 256> make_active_edges() {
    std::array<std::uint16_t, 256> m{};
    for (int c = 0; c < 256; ++c) m[c] = cube::active_edges(c);
    return m;
  }
  static constexpr std::array<std::uint16_t, 256> kActiveEdges = make_active_edges();

  const T* data_;  // the box's sample (0, 0, 0)
  const std::int64_t X_, Y_, Z_;  // the box's size in samples
  const std::int64_t row_stride_, plane_stride_;  // of the view
  const bool contiguous_ = row_stride_ == X_ && plane_stride_ == X_ * Y_;  // the box's rows are the view's
  const ViewField<T> field_;
  const Dims box_lo_;  // global index of the box's sample (0, 0, 0)
  Buffer<std::uint64_t>* const vertex_edges_;
  Buffer<std::uint64_t>* const triangle_cells_;
  const double iso_;
  const BelowTest<T> below_;
  const bool normals_;
  const bool face_groups_;
  const CutPolicy cut_;
  const PlacementRule<Real> rule_;
  const WarpConstants<Real> warp_;
  // Cut points only (no gradients, gain or Macet): vertices are written directly.
  const bool linear_ = !normals_ && cut_.gain == 0 && cut_.macet == Macet::None;
  const Vec3 spacing_, origin_;
  const Real warp_h_[3] = {Real(spacing_[0]), Real(spacing_[1]), Real(spacing_[2])};  // the warp's spacing
  const bool moves_;  // the cut policy can move vertices off the plain cut point
  StatsTally tally_;
  const CaseTable& table_;
  ProgressReporter progress_;
  ExtractStats* stats_;
  std::atomic<bool> has_nan_{false};
  Buffer<std::uint64_t>* const bad_cells_;
  const float bad_threshold_;
  std::shared_ptr<const BoxRows>* const rows_out_;
  std::mutex bad_mutex_;
  std::vector<std::uint64_t> bad_;
  // The row bookkeeping (engine/box_rows.h), kept after the run for the repair pass.
  const std::shared_ptr<BoxRows> box_ = std::make_shared<BoxRows>();
  Buffer<RowInfo>& rows_ = box_->rows;
  StateBits& bits_ = box_->bits;
  Buffer<std::uint64_t>& vertex_base_ = box_->vertex_base;
  Buffer<std::uint64_t>& triangle_base_ = box_->triangle_base;
};

template <class T>
Mesh run_kernel(const VolumeView& v, const MarchingCubesParams& p) {
  return Kernel<T>(v, p).run();
}

}  // namespace

namespace {

// The whole-grid defaults, and the check that a brick's view holds its box and halo.
MarchingCubesParams resolve_box(const VolumeView& volume, const MarchingCubesParams& in) {
  return resolve_kernel_box(volume, in, placement_halo(in.cut, in.normals));
}

}  // namespace

bool compact_unreferenced(Mesh& mesh, Buffer<std::uint64_t>* edges) {
  // Rare (NaN volumes only), so a serial compaction that keeps the order is enough.
  const std::size_t n = mesh.vertex_count();
  std::vector<std::uint32_t> remap(n, 0);
  for (std::uint32_t v : mesh.triangles) remap[v] = 1;
  std::uint32_t next = 0;
  for (std::size_t v = 0; v < n; ++v) {
    if (!remap[v]) continue;
    remap[v] = next;
    for (int a = 0; a < 3; ++a) mesh.positions[3 * next + a] = mesh.positions[3 * v + a];
    if (!mesh.normals.empty())
      for (int a = 0; a < 3; ++a) mesh.normals[3 * next + a] = mesh.normals[3 * v + a];
    if (edges) (*edges)[next] = (*edges)[v];
    ++next;
  }
  if (next == n) return false;
  for (std::uint32_t& v : mesh.triangles) v = remap[v];
  mesh.positions.resize(3 * std::size_t(next));
  if (!mesh.normals.empty()) mesh.normals.resize(3 * std::size_t(next));
  if (edges) edges->resize(next);
  return true;
}

Mesh marching_cubes(const VolumeView& volume, const MarchingCubesParams& in) {
  volume.validate();
  const MarchingCubesParams params = resolve_box(volume, in);
  for (int a = 0; a < 3; ++a)
    if (params.box_hi[a] - params.box_lo[a] < 1) {  // no cells
      if (params.vertex_edges) params.vertex_edges->clear();
      if (params.triangle_cells) params.triangle_cells->clear();
      if (params.stats) *params.stats = ExtractStats{};
      return Mesh{};
    }
  if (params.box_hi[0] - params.box_lo[0] >= std::numeric_limits<std::int32_t>::max())
    throw Error(ErrorCode::Unsupported, "volumes wider than 2^31 samples in x are not supported");
  return with_voxel_type(volume.type, [&](auto tag) { return run_kernel<voxel_of<decltype(tag)>>(volume, params); });
}

}  // namespace eg
