// The out-of-core path (accel/): bricked extraction must give the in-core mesh, welded,
// for every table and cut-point policy, and the same bytes for any thread count.
#include <gtest/gtest.h>

#include <cmath>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <set>
#include <tuple>
#include <vector>

#include "accel/brick_order.h"
#include "accel/pipeline.h"
#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "engine/grid_keys.h"
#include "edgegroups/edgegroups.h"
#include "support/mesh_sets.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::expect_same_mesh_up_to_order;
using test::view_of;

// The streamed report against the whole mesh's: every measure, exactly.
void expect_same_report(const ExtractReport& in_core, const ExtractReport& streamed) {
  const QualityReport &a = in_core.quality, &b = streamed.quality;
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.p01, b.p01);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.below_0_1, b.below_0_1);
  EXPECT_EQ(a.degenerate, b.degenerate);
  EXPECT_EQ(a.histogram, b.histogram);
  EXPECT_EQ(a.boundary_edges, b.boundary_edges);
  EXPECT_EQ(a.nonmanifold_edges, b.nonmanifold_edges);
  EXPECT_EQ(a.duplicate_vertices, b.duplicate_vertices);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.euler_characteristic, b.euler_characteristic);
  EXPECT_EQ(a.unreferenced_vertices, b.unreferenced_vertices);
  EXPECT_EQ(in_core.edge_groups.all, streamed.edge_groups.all);
  EXPECT_EQ(in_core.edge_groups.worst, streamed.edge_groups.worst);
  EXPECT_EQ(in_core.isovalue_error.min, streamed.isovalue_error.min);
  EXPECT_EQ(in_core.isovalue_error.max, streamed.isovalue_error.max);
  EXPECT_EQ(in_core.isovalue_error.samples, streamed.isovalue_error.samples);
  EXPECT_EQ(in_core.isovalue_distance.max, streamed.isovalue_distance.max);
  EXPECT_EQ(in_core.isovalue_distance.mean, streamed.isovalue_distance.mean);
  EXPECT_EQ(in_core.isovalue_distance.samples, streamed.isovalue_distance.samples);
  EXPECT_EQ(in_core.isovalue_distance.capped, streamed.isovalue_distance.capped);
  if (in_core.options.isovalue_distance) EXPECT_EQ(in_core.isovalue_distance.samples, in_core.isovalue_error.samples);
  EXPECT_TRUE(streamed.bricks.has_value());
}

struct Policy {
  const char* name;
  double displace;
  Macet macet;
  double strength;
};
const Policy kPolicies[] = {{"linear", 0.0, Macet::None, 1.0},
                            {"displace", 0.3, Macet::None, 1.0},
                            {"projection", 0.0, Macet::Projection, 1.0},
                            {"quality", 0.3, Macet::Projection, 0.5},
                            {"transform", 0.3, Macet::Transform, 0.5},
                            {"warp", 0.3, Macet::Warp, 0.5}};

ExtractOptions options_for(Table table, const Policy& p, double iso) {
  ExtractOptions o = ExtractOptions::plain(iso);
  o.table = table;
  o.displace = p.displace;
  o.macet = p.macet;
  o.macet_strength = p.strength;
  return o;
}

// Several bricks per axis, the last ones partial.
const Dims kDims{45, 38, 29};

TEST(Pipeline, BrickedEqualsInCoreForEveryTableAndPolicy) {
  const std::vector<float> field = test::wavy_field(kDims);
  const VolumeView view = view_of(field, kDims, {0.9, 1.1, 1.3}, {-3, 2, 5});
  const auto source = view_source(view);
  for (Table table : {Table::Classic, Table::EdgeGroup, Table::Dynamic})
    for (const Policy& p : kPolicies)
      for (bool normals : {false, true}) {
        SCOPED_TRACE(std::string(table_name(table)) + " " + p.name + (normals ? " normals" : ""));
        ExtractOptions o = options_for(table, p, 0.1);
        o.normals = normals;
        o.face_groups = true;
        ExtractStats guards_in_core;
        const Mesh in_core = extract(view, o, &guards_in_core);
        ASSERT_GT(in_core.triangle_count(), 1000u);
        BrickStats stats;
        ExtractReport report;
        const Mesh bricked = extract_bricked(*source, o, BrickOptions{16, 0}, &stats, &report);
        const ExtractStats& guards_bricked = report.stats;
        // Seam vertices are counted once, as in core.
        EXPECT_EQ(guards_in_core.vertices_moved, guards_bricked.vertices_moved);
        EXPECT_EQ(guards_in_core.moves_shortened, guards_bricked.moves_shortened);
        EXPECT_EQ(guards_in_core.flat_gradients, guards_bricked.flat_gradients);
        EXPECT_EQ(guards_in_core.max_displacement, guards_bricked.max_displacement);
        EXPECT_EQ(stats.bricks, 3u * 3u * 2u);
        expect_same_mesh_up_to_order(in_core, bricked);
        EXPECT_EQ(measure_quality(bricked).duplicate_vertices, 0u);
        // Measured as the pieces streamed: what the whole in-core mesh measures.
        expect_same_report(measure_extraction(in_core, view, o, guards_in_core), report);
      }
}

TEST(Pipeline, RepairedBrickedEqualsRepairedInCore) {
  // The rounded field (integers, isovalue k + 0.5) is where the pass has work to do.
  const Dims dims{41, 37, 33};
  const auto field = test::rounded_distance_field(dims, {20.2, 18.1, 16.3});
  const VolumeView view{field.data(), dims, VoxelType::UInt8, {1, 1, 1.4}, {0, 0, 0}};
  const auto source = view_source(view);
  for (Table table : {Table::Classic, Table::Dynamic}) {
    SCOPED_TRACE(table_name(table));
    ExtractOptions o = options_for(table, kPolicies[0], 12.5);
    o.repair = true;
    o.repair_threshold = 0.6;  // plenty of work on a small grid
    ExtractStats in_stats;
    const Mesh in_core = extract(view, o, &in_stats);
    ExtractReport report;
    const Mesh bricked = extract_bricked(*source, o, BrickOptions{8, 0}, nullptr, &report);
    const ExtractStats& ooc_stats = report.stats;
    EXPECT_GT(in_stats.repair.vertices_changed, 0u) << measure_quality(in_core).min << " " << in_stats.repair.passes;
    EXPECT_EQ(in_stats.repair.vertices_changed, ooc_stats.repair.vertices_changed);
    EXPECT_EQ(in_stats.repair.passes, ooc_stats.repair.passes);
    EXPECT_EQ(in_stats.repair.foldovers, ooc_stats.repair.foldovers);
    expect_same_mesh_up_to_order(in_core, bricked);
    o.face_groups = true;
    expect_same_report(measure_extraction(extract(view, o), view, o, in_stats), report);
  }
}

// The default mode streams: the pass runs tile rows as the brick slabs arrive and holds a
// window of the mesh, and the result is the in-core one for every brick size and thread
// count, on an open surface (a noisy field cut by the volume's faces) crossing many
// brick corners and on a closed one.
TEST(Pipeline, DefaultModeStreamsAndEqualsInCoreForAnyBrickSize) {
  const Dims dims{40, 36, 100};
  std::vector<float> noisy = test::noisy_field(dims);
  std::vector<float> torus = test::torus_field(dims, {20.5, 17.7, 50.2}, 12.0, 5.0);
  for (const std::vector<float>* f : {&noisy, &torus}) {
    const VolumeView view = view_of(*f, dims);
    const auto source = view_source(view);
    ExtractOptions o{0.0};  // the default mode, with work for the pass on the torus too
    o.repair_threshold = 0.5;
    ExtractStats in_stats;
    const Mesh in_core = extract(view, o, &in_stats);
    ASSERT_GT(in_stats.repair.vertices_changed, 0u);
    // The report as in core: the window measures the slabs the pass changed through the
    // field, and takes the kernel's own figures for the slabs it left alone (on the torus,
    // most of them at small bricks).
    ExtractOptions grouped = o;
    grouped.face_groups = true;
    const ExtractReport in_report = measure_extraction(extract(view, grouped), view, grouped, in_stats);
    for (std::int64_t brick : {4, 7, 16, 64}) {
      for (int threads : {1, 2}) {
        SCOPED_TRACE("brick " + std::to_string(brick) + ", threads " + std::to_string(threads));
        ExtractOptions t = o;
        t.threads = threads;
        ExtractReport report;
        BrickStats stats;
        const Mesh bricked = extract_bricked(*source, t, BrickOptions{brick, 0}, &stats, &report);
        EXPECT_EQ(in_stats.repair.vertices_changed, report.stats.repair.vertices_changed);
        EXPECT_EQ(in_stats.repair.passes, report.stats.repair.passes);
        EXPECT_EQ(in_stats.repair.foldovers, report.stats.repair.foldovers);
        expect_same_mesh_up_to_order(in_core, bricked);
        expect_same_report(in_report, report);
        if (f == &noisy && brick <= 8) {  // a surface through every slab: the window holds a part of it
          EXPECT_LT(stats.repair_window_vertices, bricked.vertex_count() / 2);
        }
      }
    }
    // A memory limit whose quarter keeps one 32^3 tile of the pass's samples: tiles are
    // evicted and read again all the time, and the mesh is the same.
    ExtractOptions t = o;
    t.threads = 2;
    ExtractReport report;
    const Mesh limited = extract_bricked(*source, t, BrickOptions{16, std::size_t(1) << 20}, nullptr, &report);
    EXPECT_EQ(in_stats.repair.vertices_changed, report.stats.repair.vertices_changed);
    expect_same_mesh_up_to_order(in_core, limited);
  }
}

TEST(Pipeline, AnyBrickSizeWeldsAClosedSurface) {
  const Dims dims{34, 30, 27};
  const std::vector<float> field = test::torus_field(dims, {16.5, 14.7, 13.2}, 9.0, 4.0);
  const VolumeView view = view_of(field, dims);
  const auto source = view_source(view);
  for (const Policy& p : {kPolicies[3], kPolicies[5]}) {  // the quality mode's projection, the warp
    const ExtractOptions o = options_for(Table::Dynamic, p, 0.0);
    const Mesh in_core = extract(view, o);
    for (std::int64_t brick : {1, 2, 5, 8, 33, 64}) {
      SCOPED_TRACE(std::string(p.name) + " brick " + std::to_string(brick));
      const Mesh bricked = extract_bricked(*source, o, BrickOptions{brick, 0});
      expect_same_mesh_up_to_order(in_core, bricked);
      const QualityReport q = measure_quality(bricked);
      EXPECT_EQ(q.boundary_edges, 0u);
      EXPECT_EQ(q.nonmanifold_edges, 0u);
      EXPECT_EQ(q.duplicate_vertices, 0u);
      EXPECT_EQ(q.euler_characteristic, 0);
    }
  }
}

TEST(Pipeline, SameBytesForAnyThreadCount) {
  const std::vector<float> field = test::wavy_field(kDims);
  const VolumeView view = view_of(field, kDims);
  const auto source = view_source(view);
  ExtractOptions o = options_for(Table::Dynamic, kPolicies[3], 0.1);
  o.normals = true;
  o.threads = 1;
  const Mesh one = extract_bricked(*source, o, BrickOptions{8, 0});
  for (int threads : {2, 8}) {
    o.threads = threads;
    EXPECT_TRUE(test::identical(one, extract_bricked(*source, o, BrickOptions{8, 0}))) << threads << " threads";
  }
}

TEST(Pipeline, ReadsOnlyActiveBricks) {
  const Dims dims{64, 64, 64};
  const std::vector<float> field = test::sphere_field(dims, {20.3, 21.1, 19.7}, 9.0);
  const VolumeView view = view_of(field, dims);
  const auto source = view_source(view);
  BrickStats stats;
  const Mesh m = extract_bricked(*source, options_for(Table::Classic, kPolicies[0], 0.0), BrickOptions{8, 0}, &stats);
  EXPECT_EQ(stats.bricks, 512u);  // ceil(63 / 8)^3
  // The sphere (radius 9) meets only the bricks within about 9 cells of its centre.
  EXPECT_GT(stats.active_bricks, 20u);
  EXPECT_LT(stats.active_bricks, 100u);
  // Brute force over the samples themselves: a brick is active when its samples
  // straddle the isovalue.
  const BrickGrid grid(dims, 8);
  std::size_t expected = 0;
  for (std::int64_t b = 0; b < grid.size(); ++b) {
    const BrickBox box = grid.box(b);
    bool below = false, above = false;
    for (std::int64_t z = box.lo[2]; z <= box.hi[2]; ++z)
      for (std::int64_t y = box.lo[1]; y <= box.hi[1]; ++y)
        for (std::int64_t x = box.lo[0]; x <= box.hi[0]; ++x) {
          const float v = field[std::size_t(x + dims[0] * (y + dims[1] * z))];
          below |= v < 0.0f;
          above |= v >= 0.0f;
        }
    expected += below && above;
  }
  EXPECT_EQ(stats.active_bricks, expected);
  EXPECT_EQ(measure_quality(m).boundary_edges, 0u);
}

TEST(Pipeline, NaNsNearTheSurface) {
  std::vector<float> field = test::sphere_field(kDims, {22, 19, 14}, 10.0);
  for (std::size_t i = 0; i < field.size(); i += 37)
    if (std::fabs(field[i]) < 1.5f) field[i] = std::nanf("");
  const VolumeView view = view_of(field, kDims);
  const auto source = view_source(view);
  ExtractOptions o = options_for(Table::Dynamic, kPolicies[3], 0.0);
  o.normals = true;
  const Mesh in_core = extract(view, o);
  const Mesh bricked = extract_bricked(*source, o, BrickOptions{8, 0});
  expect_same_mesh_up_to_order(in_core, bricked);
  for (float v : bricked.positions) ASSERT_TRUE(std::isfinite(v));
}

TEST(Pipeline, StreamsPiecesWithStableIds) {
  const std::vector<float> field = test::wavy_field(kDims);
  const auto source = view_source(view_of(field, kDims));
  struct Checker : MeshSink {
    std::uint64_t vertices = 0;
    std::size_t pieces = 0;
    bool finished = false;
    void append(const MeshPiece& p) override {
      EXPECT_EQ(p.first_vertex, vertices);
      vertices += p.vertex_count;
      for (std::size_t i = 0; i < 3 * p.triangle_count; ++i) ASSERT_LT(p.triangles[i], vertices);
      ++pieces;
    }
    void finish() override { finished = true; }
  } sink;
  extract_bricked(*source, options_for(Table::Classic, kPolicies[0], 0.1), BrickOptions{8, 0}, sink);
  EXPECT_TRUE(sink.finished);
  EXPECT_GT(sink.pieces, 10u);
}

TEST(Pipeline, BadOptionsAndFailuresLeaveTheSinkUnfinished) {
  const std::vector<float> field = test::wavy_field(kDims);
  const VolumeView view = view_of(field, kDims);
  const auto source = view_source(view);
  struct Sink : MeshSink {
    bool finished = false;
    void append(const MeshPiece&) override {}
    void finish() override { finished = true; }
  } sink;
  const ExtractOptions o = options_for(Table::Classic, kPolicies[0], 0.1);
  try {
    extract_bricked(*source, o, BrickOptions{64, 1000}, sink);
    FAIL() << "a 1000-byte memory limit was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_NE(std::string(e.what()).find("memory limit"), std::string::npos) << e.what();
  }
  EXPECT_THROW(extract_bricked(*source, o, BrickOptions{0, 0}, sink), Error);

  // A source that fails half way: the error comes out, nothing is finished.
  struct FailingSource : VolumeSource {
    const VolumeSource& inner;
    mutable std::atomic<int> reads{0};
    explicit FailingSource(const VolumeSource& s) : inner(s) {}
    const VolumeInfo& info() const override { return inner.info(); }
    void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
      if (++reads > 5) throw Error(ErrorCode::IoError, "disk gone");
      inner.read_box(lo, hi, out);
    }
  } failing(*source);
  ExtractOptions o2 = o;
  try {
    extract_bricked(failing, o2, BrickOptions{4, 0}, sink);
    FAIL() << "the failure was swallowed";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::IoError);
  }
  // Cancelling half way (one thread: the callback runs on the calling thread).
  o2.threads = 1;
  o2.progress = [](double) { return false; };
  EXPECT_THROW(extract_bricked(*source, o2, BrickOptions{4, 0}, sink), Error);
  EXPECT_FALSE(sink.finished);
}

TEST(Pipeline, BrickGridCoversEveryCellOnce) {
  for (const Dims& dims : {Dims{2, 2, 2}, Dims{65, 64, 3}, Dims{130, 1, 7}}) {
    const BrickGrid grid(dims, 64);
    std::vector<int> cells(std::size_t(std::max<std::int64_t>(1, dims[0] - 1)), 0);
    for (std::int64_t b = 0; b < grid.counts()[0]; ++b) {
      const BrickBox box = grid.box(b);
      for (std::int64_t x = box.lo[0]; x < box.hi[0]; ++x) ++cells[std::size_t(x)];
    }
    if (dims[0] > 1) {
      for (int c : cells) EXPECT_EQ(c, 1);
    }
  }
}

TEST(Pipeline, EdgeBricksAreTheBricksWhoseBoxesHoldTheEdge) {
  for (const Dims& dims : {Dims{17, 9, 13}, Dims{9, 9, 9}, Dims{2, 5, 6}}) {
    const BrickGrid grid(dims, 4);
    for (std::int64_t z = 0; z < dims[2]; ++z)
      for (std::int64_t y = 0; y < dims[1]; ++y)
        for (std::int64_t x = 0; x < dims[0]; ++x)
          for (int axis = 0; axis < 3; ++axis) {
            const std::int64_t p[3] = {x, y, z};
            if (p[axis] + 1 >= dims[axis]) continue;
            std::vector<std::int64_t> expected;
            for (std::int64_t b = 0; b < grid.size(); ++b) {
              const BrickBox box = grid.box(b);
              bool inside = true;
              for (int a = 0; a < 3; ++a)
                inside = inside && box.lo[a] <= p[a] && p[a] + (a == axis) <= box.hi[a];
              if (inside) expected.push_back(b);
            }
            std::int64_t got[4];
            const int n = grid.edge_bricks(decode_edge(edge_key(dims, x, y, z, axis), dims), got);
            std::vector<std::int64_t> found(got, got + n);
            std::sort(found.begin(), found.end());
            ASSERT_EQ(found, expected) << x << " " << y << " " << z << " axis " << axis;
          }
  }
}

TEST(Pipeline, BricksGoInMortonOrder) {
  EXPECT_EQ(morton_code({0, 0, 0}), 0u);
  EXPECT_EQ(morton_code({1, 0, 0}), 1u);
  EXPECT_EQ(morton_code({0, 1, 0}), 2u);
  EXPECT_EQ(morton_code({0, 0, 1}), 4u);
  EXPECT_EQ(morton_code({3, 5, 6}), 0b110101011u);  // z2 y2 x2 z1 y1 x1 z0 y0 x0: 1 1 0 1 0 1 0 1 1
  const std::vector<float> field = test::wavy_field(kDims);
  const auto source = view_source(view_of(field, kDims));
  const BrickGrid grid(kDims, 8);
  const std::vector<std::uint32_t> order = ordered_active_bricks(grid, compute_brick_ranges(*source, 8), 0.1);
  ASSERT_GT(order.size(), 20u);
  for (std::size_t i = 1; i < order.size(); ++i)
    EXPECT_LT(morton_code(grid.coords(order[i - 1])), morton_code(grid.coords(order[i])));
}

// What bench/brick_costs.cpp relies on: every active brick extracted alone (a run of one
// brick) gives the triangles the whole run gives it, since each cell is in one brick;
// only the vertices on the bricks' shared faces come more than once.
TEST(Pipeline, OneBrickRunsAddUpToTheWholeRun) {
  const std::vector<float> field = test::wavy_field(kDims);
  const auto source = view_source(view_of(field, kDims));
  const BrickGrid grid(kDims, 8);
  const std::vector<std::uint32_t> order = ordered_active_bricks(grid, compute_brick_ranges(*source, 8), 0.1);
  ASSERT_GT(order.size(), 20u);
  BrickOptions bricks;
  bricks.brick = 8;
  bricks.measure = false;
  for (ExtractOptions options : {ExtractOptions::plain(0.1), ExtractOptions::quality(0.1)}) {
    options.repair = false;
    Mesh whole;
    extract_brick_run(*source, options, bricks, BrickRun{&order}, *mesh_memory_sink(whole));
    ASSERT_GT(whole.triangle_count(), 0u);
    std::size_t triangles = 0, vertices = 0;
    for (std::uint32_t b : order) {
      const std::vector<std::uint32_t> one{b};
      Mesh alone;
      extract_brick_run(*source, options, bricks, BrickRun{&one}, *mesh_memory_sink(alone));
      triangles += alone.triangle_count();
      vertices += alone.vertex_count();
    }
    EXPECT_EQ(triangles, whole.triangle_count());
    EXPECT_GT(vertices, whole.vertex_count());
  }
}

}  // namespace
}  // namespace eg
