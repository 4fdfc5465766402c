// The repair pass (engine/repair.h): invariants for every table x cut policy on closed
// surfaces, determinism over threads and input order, locality, and the CLI flags.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numeric>
#include <random>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/marching_cubes.h"
#include "engine/quality.h"
#include "engine/repair.h"
#include "engine/repair_cells.h"
#include "engine/sample_field.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::TempDir;

struct Surface {
  const char* name;
  Dims dims;
  std::function<double(double, double, double)> f;  // a signed distance, negative inside
  std::int64_t euler;
};

Surface sphere() {
  const Vec3 c{9.7, 9.3, 9.9};
  return {"sphere", {20, 20, 20},
          [c](double x, double y, double z) { return std::hypot(x - c[0], y - c[1], z - c[2]) - 6.6; }, 2};
}
Surface torus() {
  const Vec3 c{15.6, 15.3, 7.7};
  return {"torus", {32, 32, 16},
          [c](double x, double y, double z) {
            const double q = std::hypot(x - c[0], y - c[1]) - 9.0;
            return std::hypot(q, z - c[2]) - 3.4;
          },
          0};
}

struct Policy {
  const char* name;
  CutPolicy cut;
};
std::vector<Policy> policies() {
  CutPolicy plain, displaced, projected, quality;
  displaced.gain = 0.3;
  projected.macet = Macet::Projection;
  quality.gain = 0.3;
  quality.macet = Macet::Projection;
  quality.strength = 0.5;
  return {{"plain", plain}, {"displaced", displaced}, {"projected", projected}, {"quality", quality}};
}

// A kernel mesh with what the repair pass needs.
struct Extraction {
  std::vector<float> samples;
  VolumeView view;
  Mesh mesh;
  Buffer<std::uint64_t> edges, cells;
};

Extraction extract_surface(const Surface& s, Table table, const CutPolicy& cut) {
  Extraction e;
  e.samples = test::sample_field(s.dims, [&](double x, double y, double z) { return float(s.f(x, y, z)); });
  e.view = test::view_of(e.samples, s.dims);
  MarchingCubesParams p;
  p.table = &case_table(table);
  p.cut = cut;
  p.face_groups = true;
  p.normals = true;
  p.vertex_edges = &e.edges;
  p.triangle_cells = &e.cells;
  e.mesh = marching_cubes(e.view, p);
  return e;
}

// The pass on the mesh found through its keys (as out of core).
ExtractStats::Repair repair_keyed(Mesh& mesh, const Buffer<std::uint64_t>& edges, const Buffer<std::uint64_t>& cells,
                                  const SampleField& field, Table table, double iso, const CutPolicy& cut,
                                  const RepairParams& params) {
  const auto target = keyed_repair_mesh(mesh, edges, cells, field, iso);
  return repair_mesh(*target, cells_below(mesh, cells, params.threshold), case_table(table), iso, cut, field, params);
}

ExtractStats::Repair repair(Extraction& e, Table table, const CutPolicy& cut, RepairParams params = {}) {
  return repair_keyed(e.mesh, e.edges, e.cells, *view_sample_field(e.view), table, 0.0, cut, params);
}

std::array<double, 3> corner(const Mesh& m, std::uint32_t v) {
  return {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
}

// Triangles whose right-hand normal points along +grad f (the analytic gradient at the
// centroid): the kernel's triangles face along -grad f.
std::size_t foldovers(const Mesh& m, const Surface& s) {
  std::size_t n = 0;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const auto a = corner(m, m.triangles[3 * t]), b = corner(m, m.triangles[3 * t + 1]), c = corner(m, m.triangles[3 * t + 2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double normal[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    double centre[3], dot = 0;
    for (int k = 0; k < 3; ++k) centre[k] = (a[k] + b[k] + c[k]) / 3;
    for (int k = 0; k < 3; ++k) {
      double hi[3] = {centre[0], centre[1], centre[2]}, lo[3] = {centre[0], centre[1], centre[2]};
      hi[k] += 1e-4, lo[k] -= 1e-4;
      dot += normal[k] * (s.f(hi[0], hi[1], hi[2]) - s.f(lo[0], lo[1], lo[2]));
    }
    n += dot > 0;
  }
  return n;
}

bool all_finite(const Mesh& m) {
  return std::all_of(m.positions.begin(), m.positions.end(), [](float x) { return std::isfinite(x); }) &&
         std::all_of(m.normals.begin(), m.normals.end(), [](float x) { return std::isfinite(x); });
}

class EveryTableAndPolicy : public ::testing::TestWithParam<std::tuple<Table, int>> {
 protected:
  Table table() const { return std::get<0>(GetParam()); }
  CutPolicy cut() const { return policies()[std::size_t(std::get<1>(GetParam()))].cut; }
};
INSTANTIATE_TEST_SUITE_P(Repair, EveryTableAndPolicy,
                         ::testing::Combine(::testing::Values(Table::Classic, Table::EdgeGroup, Table::Dynamic),
                                            ::testing::Range(0, 4)),
                         [](const auto& info) {
                           return std::string(table_name(std::get<0>(info.param))) + "_" +
                                  policies()[std::size_t(std::get<1>(info.param))].name;
                         });

TEST_P(EveryTableAndPolicy, KeepsTheMeshWeldedClosedAndUnfoldedAndNeverLowersTheWorstTriangle) {
  for (const Surface& s : {sphere(), torus()}) {
    SCOPED_TRACE(s.name);
    Extraction e = extract_surface(s, table(), cut());
    const QualityReport before = measure_quality(e.mesh);
    const std::size_t folds_before = foldovers(e.mesh, s);
    const Mesh original = e.mesh;
    const ExtractStats::Repair stats = repair(e, table(), cut());
    const QualityReport after = measure_quality(e.mesh);
    EXPECT_EQ(after.vertices, before.vertices);
    EXPECT_EQ(after.triangles, before.triangles);
    EXPECT_EQ(after.duplicate_vertices, 0u);
    EXPECT_EQ(after.unreferenced_vertices, 0u);
    EXPECT_EQ(after.boundary_edges, 0u);
    EXPECT_EQ(after.nonmanifold_edges, 0u);
    EXPECT_EQ(after.euler_characteristic, s.euler);
    EXPECT_EQ(before.euler_characteristic, s.euler);
    EXPECT_TRUE(all_finite(e.mesh));
    EXPECT_LE(foldovers(e.mesh, s), folds_before);
    EXPECT_EQ(foldovers(e.mesh, s), 0u);
    EXPECT_EQ(stats.foldovers, 0u);
    EXPECT_GE(after.min, before.min);
    EXPECT_EQ(stats.passes >= 1, before.min < RepairParams{}.threshold);  // passes only where a triangle is bad
    EXPECT_LE(stats.passes, RepairParams{}.passes);
    // The triangles keep their edges (a fixed table keeps even its triangles).
    if (table() != Table::Dynamic) {
      EXPECT_EQ(e.mesh.triangles, original.triangles);
    }
    std::size_t changed = 0;
    for (std::size_t v = 0; v < e.mesh.vertex_count(); ++v)
      changed += !std::equal(e.mesh.positions.begin() + 3 * v, e.mesh.positions.begin() + 3 * v + 3,
                             original.positions.begin() + 3 * v);
    EXPECT_EQ(changed, stats.vertices_changed);
  }
}

TEST_P(EveryTableAndPolicy, GivesTheSameMeshForAnyThreadCount) {
  const Surface s = torus();
  Mesh first;
  for (int threads : {1, 2, 8}) {
    Extraction e = extract_surface(s, table(), cut());
    tbb::task_arena arena(threads);  // the pass runs in its caller's arena
    arena.execute([&] { repair(e, table(), cut(), RepairParams{}); });
    if (threads == 1)
      first = e.mesh;
    else
      EXPECT_TRUE(test::identical(first, e.mesh)) << threads << " threads";
  }
}

// The two ways of finding a cell's vertices and triangles (the kernel's row bookkeeping,
// in core; the keys, out of core) give the same mesh.
TEST_P(EveryTableAndPolicy, KernelBookkeepingAndKeysGiveTheSameMesh) {
  for (const Surface& s : {sphere(), torus()}) {
    SCOPED_TRACE(s.name);
    Extraction e = extract_surface(s, table(), cut());
    const ExtractStats::Repair keyed = repair(e, table(), cut());

    Extraction k;
    k.samples = e.samples;
    k.view = test::view_of(k.samples, s.dims);
    MarchingCubesParams p;
    p.table = &case_table(table());
    p.cut = cut();
    p.face_groups = true;
    p.normals = true;
    Buffer<std::uint64_t> bad;
    std::shared_ptr<const BoxRows> rows;
    p.bad_cells = &bad;
    p.bad_threshold = RepairParams{}.threshold;
    p.rows_out = &rows;
    k.mesh = marching_cubes(k.view, p);
    EXPECT_EQ(std::vector<std::uint64_t>(bad.begin(), bad.end()),
              cells_below(k.mesh, extract_surface(s, table(), cut()).cells, RepairParams{}.threshold));
    const auto target = kernel_repair_mesh(k.mesh, rows, case_table(table()), Dims{0, 0, 0});
    const ExtractStats::Repair kernel = repair_mesh(*target, std::vector<std::uint64_t>(bad.begin(), bad.end()),
                                                    case_table(table()), 0.0, cut(), *view_sample_field(k.view), {});
    compact_unreferenced(k.mesh);
    EXPECT_TRUE(test::identical(e.mesh, k.mesh));
    EXPECT_EQ(keyed.vertices_changed, kernel.vertices_changed);
    EXPECT_EQ(keyed.passes, kernel.passes);
    EXPECT_EQ(keyed.foldovers, kernel.foldovers);
  }
}

// Vertices and triangles in another order (and each triangle's corners rotated): the same
// positions per grid edge and the same triangles, as sets.
TEST_P(EveryTableAndPolicy, DependsOnlyOnTheMeshNotOnItsOrder) {
  const Surface s = sphere();
  Extraction e = extract_surface(s, table(), cut());
  Extraction p = e;
  std::mt19937 rng(7);
  const std::size_t V = e.mesh.vertex_count(), T = e.mesh.triangle_count();
  std::vector<std::uint32_t> new_id(V);
  std::iota(new_id.begin(), new_id.end(), 0u);
  std::shuffle(new_id.begin(), new_id.end(), rng);
  for (std::size_t v = 0; v < V; ++v) {
    for (int a = 0; a < 3; ++a) {
      p.mesh.positions[3 * new_id[v] + a] = e.mesh.positions[3 * v + a];
      p.mesh.normals[3 * new_id[v] + a] = e.mesh.normals[3 * v + a];
    }
    p.edges[new_id[v]] = e.edges[v];
  }
  std::vector<std::size_t> order(T);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::shuffle(order.begin(), order.end(), rng);
  for (std::size_t t = 0; t < T; ++t) {
    const std::size_t from = order[t];
    const int r = int(t % 3);
    for (int k = 0; k < 3; ++k) p.mesh.triangles[3 * t + k] = new_id[e.mesh.triangles[3 * from + (k + r) % 3]];
    p.mesh.face_groups[t] = e.mesh.face_groups[from];
    p.cells[t] = e.cells[from];
  }
  const auto stats_e = repair(e, table(), cut()), stats_p = repair(p, table(), cut());
  EXPECT_EQ(stats_e.vertices_changed, stats_p.vertices_changed);
  EXPECT_EQ(stats_e.passes, stats_p.passes);

  auto by_edge = [](const Extraction& x) {
    std::map<std::uint64_t, std::array<float, 6>> m;
    for (std::size_t v = 0; v < x.mesh.vertex_count(); ++v)
      m[x.edges[v]] = {x.mesh.positions[3 * v], x.mesh.positions[3 * v + 1], x.mesh.positions[3 * v + 2],
                       x.mesh.normals[3 * v], x.mesh.normals[3 * v + 1], x.mesh.normals[3 * v + 2]};
    return m;
  };
  auto triangles = [](const Extraction& x) {  // (edge keys from the smallest, winding kept; cell; group)
    std::multiset<std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, std::uint64_t, int>> m;
    for (std::size_t t = 0; t < x.mesh.triangle_count(); ++t) {
      std::uint64_t k[3];
      for (int i = 0; i < 3; ++i) k[i] = x.edges[x.mesh.triangles[3 * t + i]];
      const int r = int(std::min_element(k, k + 3) - k);
      m.emplace(k[r], k[(r + 1) % 3], k[(r + 2) % 3], x.cells[t], x.mesh.face_groups[t]);
    }
    return m;
  };
  EXPECT_EQ(by_edge(e), by_edge(p));
  EXPECT_EQ(triangles(e), triangles(p));
}

// A field that records which samples are read.
class RecordingField : public SampleField {
 public:
  explicit RecordingField(const SampleField& f) : f_(f) {}
  double value(std::int64_t x, std::int64_t y, std::int64_t z) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    read_.insert({x, y, z});
    return f_.value(x, y, z);
  }
  Dims dims() const override { return f_.dims(); }
  Vec3 spacing() const override { return f_.spacing(); }
  Vec3 origin() const override { return f_.origin(); }
  VoxelType type() const override { return f_.type(); }
  std::set<std::array<std::int64_t, 3>> read() const { return read_; }

 private:
  const SampleField& f_;
  mutable std::mutex mutex_;
  mutable std::set<std::array<std::int64_t, 3>> read_;
};

TEST(Repair, TouchesOnlyTheNeighbourhoodsOfBadTriangles) {
  const Surface s = torus();
  const CutPolicy plain;
  Extraction e = extract_surface(s, Table::Dynamic, plain);
  const Mesh original = e.mesh;
  const double threshold = 0.1;
  // Cells holding a bad triangle, and the vertices of their triangles.
  std::set<std::uint64_t> bad_cells;
  for (std::size_t t = 0; t < e.mesh.triangle_count(); ++t) {
    const float* p = e.mesh.positions.data();
    const std::uint32_t* v = e.mesh.triangles.data() + 3 * t;
    if (radius_ratio(p + 3 * v[0], p + 3 * v[1], p + 3 * v[2]) < threshold) bad_cells.insert(e.cells[t]);
  }
  std::set<std::uint32_t> near;
  for (std::size_t t = 0; t < e.mesh.triangle_count(); ++t)
    if (bad_cells.count(e.cells[t]))
      for (int k = 0; k < 3; ++k) near.insert(e.mesh.triangles[3 * t + k]);
  ASSERT_FALSE(bad_cells.empty());
  ASSERT_LT(near.size(), e.mesh.vertex_count() / 3);

  const auto field = view_sample_field(e.view);
  RecordingField recording(*field);
  RepairParams one;
  one.passes = 1;
  one.threshold = threshold;
  const auto stats = repair_keyed(e.mesh, e.edges, e.cells, recording, Table::Dynamic, 0.0, plain, one);
  EXPECT_EQ(stats.passes, 1);
  EXPECT_GT(stats.vertices_changed, 0u);
  for (std::size_t v = 0; v < e.mesh.vertex_count(); ++v)
    if (!std::equal(e.mesh.positions.begin() + 3 * v, e.mesh.positions.begin() + 3 * v + 3, original.positions.begin() + 3 * v)) {
      EXPECT_TRUE(near.count(std::uint32_t(v))) << "vertex " << v << " moved but is not near a bad triangle";
    }
  // Samples read: within two samples of a bad cell (its neighbours' corners and the
  // central-difference stencils of their edges).
  for (const auto& q : recording.read()) {
    bool close = false;
    for (std::uint64_t id : bad_cells) {
      std::int64_t c[3];
      decode_cell(id, s.dims, c);
      bool in = true;
      for (int a = 0; a < 3; ++a) in &= q[a] >= c[a] - 2 && q[a] <= c[a] + 3;
      if (in) close = true;
    }
    EXPECT_TRUE(close) << q[0] << " " << q[1] << " " << q[2];
  }
  EXPECT_LT(recording.read().size(), std::size_t(s.dims[0] * s.dims[1] * s.dims[2]) / 4);
}

TEST(Repair, LeavesAMeshWithoutBadTrianglesUnchanged) {
  const Surface s = sphere();
  const CutPolicy plain;
  Extraction e = extract_surface(s, Table::Dynamic, plain);
  const double worst = measure_quality(e.mesh).min;
  const Mesh original = e.mesh;
  RepairParams p;
  p.threshold = worst * 0.999;
  const auto stats = repair(e, Table::Dynamic, plain, p);
  EXPECT_TRUE(test::identical(original, e.mesh));
  EXPECT_EQ(stats.passes, 0);
  EXPECT_EQ(stats.vertices_changed, 0u);
}

TEST(Repair, RaisesTheWorstTriangleOfPlainMarchingCubes) {
  for (const Surface& s : {sphere(), torus()}) {
    const CutPolicy plain;
    Extraction e = extract_surface(s, Table::Dynamic, plain);
    const double before = measure_quality(e.mesh).min;
    const auto stats = repair(e, Table::Dynamic, plain);
    const double after = measure_quality(e.mesh).min;
    EXPECT_GT(after, before + 0.05) << s.name;
    EXPECT_GT(stats.vertices_changed, 0u);
  }
}

TEST(Repair, RejectsAMeshThatDoesNotMatchItsKeys) {
  const Surface s = sphere();
  Extraction e = extract_surface(s, Table::Dynamic, CutPolicy{});
  Buffer<std::uint64_t> short_edges(e.edges.begin(), e.edges.end() - 1);
  const auto field = view_sample_field(e.view);
  EXPECT_THROW(repair_keyed(e.mesh, short_edges, e.cells, *field, Table::Dynamic, 0.0, CutPolicy{}, {}), Error);
  // Another isovalue: other cases in the cells, so the triangles do not fit.
  EXPECT_THROW(repair_keyed(e.mesh, e.edges, e.cells, *field, Table::Dynamic, 2.5, CutPolicy{}, {}), Error);
}

TEST(Repair, ExtractRunsItOnCubesOnlyAndReportsIt) {
  const Surface s = sphere();
  const auto samples = test::sample_field(s.dims, [&](double x, double y, double z) { return float(s.f(x, y, z)); });
  ExtractOptions o = ExtractOptions::plain(0.0);
  o.table = Table::Dynamic;
  o.repair = true;
  ExtractStats stats;
  const Mesh m = extract(test::view_of(samples, s.dims), o, &stats);
  EXPECT_GE(stats.repair.passes, 1);
  EXPECT_GT(stats.repair.vertices_changed, 0u);
  EXPECT_GT(stats.repair.seconds, 0.0);
  o.repair = false;
  EXPECT_LT(measure_quality(extract(test::view_of(samples, s.dims), o)).min, measure_quality(m).min);
  o.repair = true;
  o.cell = Cell::Kuhn;
  EXPECT_THROW(extract(test::view_of(samples, s.dims), o), Error);
  o.cell = Cell::Cube;
  o.repair_threshold = 0;
  EXPECT_THROW(extract(test::view_of(samples, s.dims), o), Error);
  o.repair_threshold = 0.35;
  o.repair_passes = 0;
  EXPECT_THROW(extract(test::view_of(samples, s.dims), o), Error);
}

// NaN samples: their cells have no triangles and the pass leaves them alone (the default
// mode extracts the rest), with every position finite.
TEST(Repair, DefaultModeSkipsTheCellsOfNaNSamples) {
  const Surface s = torus();
  auto samples = test::sample_field(s.dims, [&](double x, double y, double z) { return float(s.f(x, y, z)); });
  std::size_t nans = 0;
  for (std::int64_t z = 0; z < s.dims[2]; ++z)
    for (std::int64_t y = 0; y < s.dims[1]; ++y)
      for (std::int64_t x = 0; x < s.dims[0]; ++x)
        if ((x * 7 + y * 3 + z * 5) % 41 == 0) {
          samples[std::size_t(x + s.dims[0] * (y + s.dims[1] * z))] = std::nanf("");
          ++nans;
        }
  ASSERT_GT(nans, 100u);
  ExtractStats stats;
  const Mesh m = extract(test::view_of(samples, s.dims), ExtractOptions{0.0}, &stats);
  EXPECT_GT(m.triangle_count(), 1000u);
  EXPECT_TRUE(all_finite(m));
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.unreferenced_vertices, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_GE(stats.repair.passes, 1);
  // The same cells hold triangles as without the repair (only positions and the dynamic
  // table's choices change).
  ExtractOptions no_repair{0.0};
  no_repair.repair = false;
  const Mesh kernel = extract(test::view_of(samples, s.dims), no_repair);
  EXPECT_EQ(kernel.triangle_count(), m.triangle_count());
  EXPECT_EQ(kernel.vertex_count(), m.vertex_count());
}

const std::string kDemo = std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz";

TEST(RepairCli, PlainImpliesNoRepairUnlessAskedFor) {
  TempDir tmp;
  auto stats = [&](const std::string& flags) {
    const auto r = test::run_cli("extract '" + kDemo + "' -q --iso 140.5 -o '" + tmp.file("m.ply") + "' --stats '" +
                                 tmp.file("s.json") + "' " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(test::read_file(tmp.file("s.json")));
  };
  const auto quality = stats(""), plain = stats("--plain"), plain_repair = stats("--plain --repair"),
             off = stats("--no-repair"), strict = stats("--repair-threshold 0.5 --repair-passes 2");
  for (const auto* j : {&quality, &plain, &plain_repair, &off, &strict})
    for (const char* k : {"vertices_changed", "passes", "seconds", "foldovers"}) EXPECT_TRUE((*j)["repair"].contains(k)) << k;
  EXPECT_EQ(plain["repair"]["passes"], 0);
  EXPECT_EQ(plain["repair"]["vertices_changed"], 0);
  EXPECT_GE(plain_repair["repair"]["passes"].get<int>(), 1);
  EXPECT_GT(plain_repair["repair"]["vertices_changed"].get<int>(), 0);
  EXPECT_GT(plain_repair["quality"]["min"].get<double>(), plain["quality"]["min"].get<double>());
  EXPECT_EQ(off["repair"]["passes"], 0);
  EXPECT_GE(quality["quality"]["min"].get<double>(), off["quality"]["min"].get<double>());
  EXPECT_LE(strict["repair"]["passes"].get<int>(), 2);
  EXPECT_EQ(strict["repair"]["threshold"], 0.5);
  EXPECT_EQ(quality["triangles"], plain["triangles"]);
  EXPECT_EQ(plain_repair["topology"]["duplicate_vertices"], 0);
}

TEST(RepairCli, RefusesRepairOnTetrahedra) {
  TempDir tmp;
  const std::string base = "extract '" + kDemo + "' -q --iso 140.5 -o '" + tmp.file("m.ply") + "' --cell kuhn";
  EXPECT_EQ(test::run_cli(base).exit_code, 0);  // no repair by default on tetrahedra
  const auto r = test::run_cli(base + " --repair");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("repair"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace eg
