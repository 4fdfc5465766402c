// The vertex pass's per-task cache of row gradients and warp (engine/row_cache.h): the
// tile order visits every row once, the cache fills only the points asked for, once, and the
// kernel's vertices through it are the scalar rule's, bit for bit, on a grid whose rows
// have different trim ranges and whose y size is not a multiple of the tile.
#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "engine/grid_keys.h"
#include "engine/marching_cubes.h"
#include "engine/row_cache.h"
#include "engine/sample_field.h"
#include "engine/vertex_placement.h"
#include "support/test_support.h"

namespace eg {
namespace {

TEST(RowCache, TileOrderVisitsEveryRowOnceTileBySlice) {
  for (const auto& [Y, Z] : std::vector<std::pair<std::int64_t, std::int64_t>>{{1, 1}, {8, 3}, {37, 5}, {17, 1}, {3, 9}}) {
    std::set<std::int64_t> seen;
    std::int64_t previous = -1;
    for (std::int64_t o = 0; o < Y * Z; ++o) {
      const std::int64_t r = tile_row(o, Y, Z);
      ASSERT_GE(r, 0);
      ASSERT_LT(r, Y * Z);
      EXPECT_TRUE(seen.insert(r).second) << Y << " " << Z << " " << o;
      if (previous >= 0 && previous / Y == r / Y && (previous % Y) / kTileRows == (r % Y) / kTileRows)
        EXPECT_EQ(r, previous + 1);  // y fastest inside a tile's slice
      previous = r;
    }
    EXPECT_EQ(seen.size(), std::size_t(Y * Z));
  }
  // The second tile of a 37-row grid starts after all slices of the first.
  EXPECT_EQ(tile_row(8 * 5, 37, 5), 8);
  EXPECT_EQ(tile_row(8, 37, 5), 37);
}

TEST(RowCache, FillsEachPointAskedForOnce) {
  RowCache<float> cache(64, 2);
  std::vector<std::pair<std::int64_t, std::int64_t>> fills;
  auto row = [&](std::int64_t gy, std::int64_t gz, std::int64_t x0, std::int64_t x1) {
    RowCache<float>::Row r = cache.row(gy, gz);
    for (std::int64_t p = x0; p <= x1; ++p) {
      if (!r.claim(p)) continue;
      if (!fills.empty() && fills.back().second + 1 == p)
        ++fills.back().second;  // runs of consecutive points, to compare
      else
        fills.emplace_back(p, p);
      r.values[p] = float(gy * 1000 + gz * 100 + p);
    }
    return r.values;
  };
  using Fills = std::vector<std::pair<std::int64_t, std::int64_t>>;
  float* a = row(3, 4, 5, 10);
  EXPECT_EQ(fills, (Fills{{5, 10}}));
  EXPECT_EQ(row(3, 4, 6, 9), a);  // inside: nothing to fill
  EXPECT_EQ(fills.size(), 1u);
  row(3, 4, 3, 12);
  EXPECT_EQ(fills, (Fills{{5, 10}, {3, 4}, {11, 12}}));
  row(3, 4, 20, 22);  // beyond the filled points: only the points asked for
  row(3, 4, 14, 14);
  row(3, 4, 12, 21);
  EXPECT_EQ(fills, (Fills{{5, 10}, {3, 4}, {11, 12}, {20, 22}, {14, 14}, {13, 13}, {15, 19}}));
  for (std::int64_t x = 3; x <= 22; ++x) EXPECT_EQ(a[x], float(3400 + x));
  // Another row in the same slot starts afresh.
  fills.clear();
  float* b = row(3 + kTileRows + 1, 4, 0, 2);
  EXPECT_EQ(b, a);
  EXPECT_EQ(fills, (Fills{{0, 2}}));
  EXPECT_EQ(b[1], float((3 + kTileRows + 1) * 1000 + 400 + 1));
  // The rows a tile's slice and the next one read live in distinct slots.
  std::set<float*> slots;
  for (std::int64_t gz = 6; gz <= 7; ++gz)
    for (std::int64_t gy = 16; gy <= 16 + kTileRows; ++gy) slots.insert(row(gy, gz, 0, 0));
  EXPECT_EQ(slots.size(), std::size_t(2 * (kTileRows + 1)));
}

TEST(RowCache, KernelVerticesAreTheScalarRulesOnEveryTile) {
  // A wavy field with a sparse part (rows of different trims), 37 rows of y (tiles of 8
  // and one of 5), non-unit spacing; float placement (float32 samples) and double
  // (float64); the warp and the projection, with normals; 1 and 2 threads.
  const Dims dims{45, 37, 29};
  std::vector<float> f = test::wavy_field(dims);
  for (std::int64_t i = 0; i < std::int64_t(f.size()); ++i)
    if ((i / dims[0]) % dims[1] < 12) f[std::size_t(i)] = 1.0f;  // the first 12 rows of y stay above
  std::vector<double> wide(f.begin(), f.end());
  const Vec3 spacing{1.0, 0.8, 1.3};
  const VolumeView views[] = {test::view_of(f, dims, spacing),
                              VolumeView{wide.data(), dims, VoxelType::Float64, spacing, {1, -2, 0}}};
  for (const VolumeView& v : views)
    for (Macet macet : {Macet::Warp, Macet::Projection})
      for (int threads : {1, 2}) {
        SCOPED_TRACE(std::string(voxel_type_name(v.type)) + " " + macet_name(macet) + " " + std::to_string(threads));
        ExtractOptions o = ExtractOptions::plain(0.1);
        o.macet = macet;
        o.displace = 0.3;
        o.normals = true;
        o.threads = threads;
        MarchingCubesParams p = plan_extraction(o).cubes;
        Buffer<std::uint64_t> edges;
        p.vertex_edges = &edges;
        const Mesh m = marching_cubes(v, p);
        ASSERT_GT(m.vertex_count(), 2000u);
        const std::unique_ptr<SampleField> samples = view_sample_field(v);
        ExtractStats ignored;
        for (std::size_t i = 0; i < edges.size(); ++i) {
          const GridEdge e = decode_edge(edges[i], v.dims);
          const PlacedVertex q =
              places_in_float(v.type)
                  ? place_vertex(*samples, e.p, e.axis, 0.1, PlacementRule<float>(p.cut), true, false, ignored)
                  : place_vertex(*samples, e.p, e.axis, 0.1, PlacementRule<double>(p.cut), true, false, ignored);
          for (int a = 0; a < 3; ++a) {
            ASSERT_EQ(m.positions[3 * i + a], float(q.position[a])) << i << " " << a;
            ASSERT_EQ(m.normals[3 * i + a], float(q.normal[a])) << i << " " << a;
          }
        }
      }
}

}  // namespace
}  // namespace eg
