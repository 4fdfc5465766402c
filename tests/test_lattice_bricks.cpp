// Marching Tetrahedra out of core: the brick pipeline on Kuhn and BCC lattices must give
// the in-core mesh (vertices bit for bit, triangles as sets, the same vertex count, so
// welded) for any brick size and thread count, on closed and open surfaces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "engine/cut_policy.h"
#include "engine/grid_keys.h"
#include "engine/lattice_bricks.h"
#include "engine/tet_lattice.h"
#include "support/mesh_sets.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::expect_same_mesh_up_to_order;
using test::view_of;

const Cell kLattices[] = {Cell::Kuhn, Cell::Bcc};

std::string name(Cell cell) { return cell == Cell::Bcc ? "bcc" : "kuhn"; }

// The option sets the pipeline must carry: plain, with normals and face groups (the
// halo for gradients), with the gain.
std::vector<ExtractOptions> option_sets(Cell cell, double iso) {
  ExtractOptions plain = ExtractOptions::plain(iso, cell);
  ExtractOptions normals = plain;
  normals.normals = true;
  normals.face_groups = true;
  ExtractOptions gain = plain;
  gain.displace = 0.3;
  gain.face_groups = true;
  return {plain, normals, gain};
}

void expect_closed(const Mesh& m) {
  const QualityReport q = measure_quality(m);
  EXPECT_GT(q.triangles, 0u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
}

// Every brick size and thread count against the in-core mesh of `view`.
void expect_bricked_equals_in_core(const VolumeView& view, const std::vector<ExtractOptions>& sets,
                                   const std::vector<std::int64_t>& bricks, bool closed) {
  const auto source = view_source(view);
  for (const ExtractOptions& o : sets) {
    ExtractStats guards_in_core;
    const Mesh in_core = extract(view, o, &guards_in_core);
    ASSERT_GT(in_core.triangle_count(), 0u);
    if (closed) expect_closed(in_core);
    for (std::int64_t brick : bricks)
      for (int threads : {1, 2}) {
        SCOPED_TRACE(name(o.cell) + " normals " + std::to_string(o.normals) + " gain " + std::to_string(o.displace) +
                     " brick " + std::to_string(brick) + " threads " + std::to_string(threads));
        ExtractOptions t = o;
        t.threads = threads;
        ExtractReport report;
        const Mesh bricked = extract_bricked(*source, t, BrickOptions{brick, 0}, nullptr, &report);
        expect_same_mesh_up_to_order(in_core, bricked);
        // The topology counted as the pieces stream is the welded mesh's.
        const QualityReport q = measure_quality(bricked);
        EXPECT_EQ(report.quality.boundary_edges, q.boundary_edges);
        EXPECT_EQ(report.quality.euler_characteristic, q.euler_characteristic);
        EXPECT_EQ(report.quality.triangles, in_core.triangle_count());
        // A vertex several bricks make is counted once, as in core.
        EXPECT_EQ(report.stats.vertices_moved, guards_in_core.vertices_moved);
        EXPECT_EQ(report.stats.flat_gradients, guards_in_core.flat_gradients);
        EXPECT_EQ(report.stats.max_displacement, guards_in_core.max_displacement);
      }
  }
}

TEST(LatticeBricks, ClosedSurfaceForAnyBrickSize) {
  // The torus keeps two sample layers off every face: closed for BCC too.
  const Dims dims{34, 30, 27};
  const std::vector<float> field = test::torus_field(dims, {16.5, 14.7, 13.2}, 9.0, 4.0);
  const VolumeView view = view_of(field, dims, {0.9, 1.1, 1.3}, {-3, 2, 5});
  for (Cell cell : kLattices) expect_bricked_equals_in_core(view, option_sets(cell, 0.0), {4, 5, 7, 16, 33, 64}, true);
}

TEST(LatticeBricks, OpenSurfaceThroughTheVolumeBoundary) {
  const Dims dims{45, 38, 29};  // several bricks per axis, the last ones partial
  const std::vector<float> field = test::wavy_field(dims);
  const VolumeView view = view_of(field, dims);
  for (Cell cell : kLattices) expect_bricked_equals_in_core(view, option_sets(cell, 0.1), {4, 6, 13, 64}, false);
}

TEST(LatticeBricks, SurfaceThroughBrickCorners) {
  // A sphere centred on the corner shared by eight bricks of 8 (and of 4 and 16), and
  // integer samples equal to the isovalue on the seams.
  const Dims dims{33, 33, 33};
  const std::vector<float> sphere = test::sphere_field(dims, {16.0, 16.0, 16.0}, 5.5);
  const std::vector<std::uint8_t> rounded = test::rounded_distance_field(dims, {16.0, 16.0, 16.0});
  const VolumeView rounded_view{rounded.data(), dims, VoxelType::UInt8, {1, 1, 1}, {0, 0, 0}};
  for (Cell cell : kLattices) {
    expect_bricked_equals_in_core(view_of(sphere, dims), option_sets(cell, 0.0), {4, 8, 16}, true);
    expect_bricked_equals_in_core(rounded_view, option_sets(cell, 8.0), {4, 8, 16}, true);
  }
}

TEST(LatticeBricks, SurfaceBetweenABricksLastSamplesAndTheNextCentres) {
  // f = x - 8.25: brick 0 of size 8 holds x = 0..8, all below, yet its BCC tetrahedra
  // of cell 7 join the centre x = 7.5 to the centre x = 8.5, above. The brick is active
  // through its grown range (engine/brick_ranges.h).
  const Dims dims{20, 9, 9};
  const std::vector<float> field = test::sample_field(dims, [](double x, double, double) { return float(x - 8.25); });
  const VolumeView view = view_of(field, dims);
  const auto source = view_source(view);
  const ExtractOptions o = ExtractOptions::plain(0.0, Cell::Bcc);
  const Mesh in_core = extract(view, o);
  ASSERT_GT(in_core.triangle_count(), 0u);
  expect_same_mesh_up_to_order(in_core, extract_bricked(*source, o, BrickOptions{8, 0}));
}

TEST(LatticeBricks, NaNsNearTheSurface) {
  const Dims dims{45, 38, 29};
  std::vector<float> field = test::wavy_field(dims);
  for (std::size_t i = 0; i < field.size(); i += 37)
    if (std::abs(field[i] - 0.1f) < 0.3f) field[i] = std::numeric_limits<float>::quiet_NaN();
  const VolumeView view = view_of(field, dims);
  const auto source = view_source(view);
  for (Cell cell : kLattices) {
    const ExtractOptions o = ExtractOptions::plain(0.1, cell);
    const Mesh in_core = extract(view, o);
    for (std::int64_t brick : {4, 8}) {
      SCOPED_TRACE(name(cell) + " brick " + std::to_string(brick));
      expect_same_mesh_up_to_order(in_core, extract_bricked(*source, o, BrickOptions{brick, 0}));
    }
  }
}

TEST(LatticeBricks, SameBytesForAnyThreadCount) {
  const Dims dims{45, 38, 29};
  const std::vector<float> field = test::wavy_field(dims);
  const auto source = view_source(view_of(field, dims));
  for (Cell cell : kLattices) {
    ExtractOptions o = option_sets(cell, 0.1)[1];
    o.threads = 1;
    const Mesh one = extract_bricked(*source, o, BrickOptions{8, 0});
    for (int threads : {2, 3, 8}) {
      o.threads = threads;
      EXPECT_TRUE(test::identical(one, extract_bricked(*source, o, BrickOptions{8, 0})))
          << name(cell) << ", " << threads << " threads";
    }
  }
}

TEST(LatticeBricks, StencilIsDeclaredOnce) {
  const CutPolicy plain;
  EXPECT_EQ(surface_halo(Cell::Cube), 0);
  EXPECT_EQ(surface_halo(Cell::Kuhn), 0);
  EXPECT_EQ(surface_halo(Cell::Bcc), 1);
  EXPECT_EQ(placement_halo(plain, false, Cell::Kuhn), 0);
  EXPECT_EQ(placement_halo(plain, true, Cell::Kuhn), 1);
  EXPECT_EQ(placement_halo(plain, false, Cell::Bcc), 1);
  EXPECT_EQ(placement_halo(plain, true, Cell::Bcc), 1);
  // The lattice reads one sample past its cell exactly when it has a surface halo.
  EXPECT_EQ(tet::lattice(Cell::Kuhn).reach - 1, surface_halo(Cell::Kuhn));
  EXPECT_EQ(tet::lattice(Cell::Bcc).reach - 1, surface_halo(Cell::Bcc));
}

TEST(LatticeBricks, GrownRangesJoinTheNextBricks) {
  BrickRanges r;
  r.brick = 4;
  r.counts = {2, 2, 1};
  r.min = {0, 5, std::nan(""), -1};
  r.max = {1, 6, std::nan(""), 2};
  const BrickRanges g = grown_ranges(r, 1);
  EXPECT_EQ(g.min, (std::vector<double>{-1, -1, -1, -1}));
  EXPECT_EQ(g.max, (std::vector<double>{6, 6, 2, 2}));
  EXPECT_EQ(grown_ranges(r, 0).min[2] != grown_ranges(r, 0).min[2], true);  // no halo: unchanged (NaN stays)
  EXPECT_THROW(grown_ranges(r, 5), Error);
}

TEST(LatticeBricks, EdgeBricksAreTheOwnersOfTheTetrahedraOnTheEdge) {
  // Brute force: a lattice edge's bricks are those whose cells list a tetrahedron with it.
  const Dims dims{9, 8, 7};
  const BrickGrid grid(dims, 3);
  for (Cell cell : kLattices) {
    const tet::TetLattice& lat = tet::lattice(cell);
    const int types = int(lat.edges.size());
    std::vector<std::vector<std::int64_t>> expected(std::size_t(dims[0] * dims[1] * dims[2] * types));
    for (std::int64_t z = 0; z + 1 < dims[2]; ++z)
      for (std::int64_t y = 0; y + 1 < dims[1]; ++y)
        for (std::int64_t x = 0; x + 1 < dims[0]; ++x) {
          const std::int64_t c[3] = {x, y, z};
          for (const tet::LatticeTet& t : lat.tets) {
            if (x + t.lim[0] >= dims[0] || y + t.lim[1] >= dims[1] || z + t.lim[2] >= dims[2]) continue;
            for (const tet::TetEdgeRef& e : t.edge) {
              const std::uint64_t key = lattice_edge_key(dims, types, x + e.anchor[0], y + e.anchor[1],
                                                         z + e.anchor[2], e.type);
              auto& list = expected[std::size_t(key)];
              const std::int64_t b = grid.cell_brick(c);
              if (std::find(list.begin(), list.end(), b) == list.end()) list.push_back(b);
            }
          }
        }
    std::size_t shared = 0;
    for (std::size_t key = 0; key < expected.size(); ++key) {
      std::int64_t out[kMaxLatticeEdgeBricks];
      const int n = lattice_edge_bricks(grid, lat, key, out);
      std::vector<std::int64_t> got(out, out + n), want = expected[key];
      std::sort(got.begin(), got.end());
      std::sort(want.begin(), want.end());
      ASSERT_EQ(got, want) << name(cell) << " key " << key;
      shared += want.size() > 1;
    }
    EXPECT_GT(shared, 100u);
  }
}

}  // namespace
}  // namespace eg
