// Regions of interest (ExtractOptions::box): the mesh of a box is the part of the
// whole-volume mesh in the box's cells, in every mode (with the repair pass too), in core
// and out of core, where only the bricks meeting the box are read.
#include <algorithm>
#include <array>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "engine/grid_keys.h"
#include "engine/marching_cubes.h"
#include "engine/repair.h"
#include "engine/sample_field.h"
#include "support/error_of.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::HasSubstr;
using test::error_of;

using Triangle = std::array<float, 9>;  // corner positions, rotated to start at the least corner

std::multiset<Triangle> triangles_of(const Mesh& m, const std::vector<bool>* keep = nullptr) {
  std::multiset<Triangle> out;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    if (keep && !(*keep)[t]) continue;
    std::array<std::array<float, 3>, 3> c;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[k][a] = m.positions[3 * m.triangles[3 * t + k] + a];
    const int first = int(std::min_element(c.begin(), c.end()) - c.begin());  // orientation kept
    Triangle tri;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) tri[3 * k + a] = c[(first + k) % 3][a];
    out.insert(tri);
  }
  return out;
}

// The whole-volume mesh, straight from the kernel (and the repair pass), with the cell
// of every triangle: what the box's mesh must be a part of.
Mesh whole_mesh(const VolumeView& view, const ExtractOptions& options, Buffer<std::uint64_t>& cells) {
  ExtractionPlan plan = plan_extraction(options);
  MarchingCubesParams& p = plan.cubes;
  p.triangle_cells = &cells;
  if (!plan.repair) return marching_cubes(view, p);
  Buffer<std::uint64_t> bad;
  std::shared_ptr<const BoxRows> rows;
  p.bad_cells = &bad;
  p.bad_threshold = plan.repair_params.threshold;
  p.rows_out = &rows;
  Mesh m = marching_cubes(view, p);
  const std::unique_ptr<RepairMesh> target = kernel_repair_mesh(m, rows, *p.table, Dims{0, 0, 0});
  repair_mesh(*target, std::vector<std::uint64_t>(bad.begin(), bad.end()), *p.table, p.isovalue, p.cut,
              *view_sample_field(view), plan.repair_params);
  return m;  // the pass keeps every triangle in its cell's slots: `cells` still holds
}

std::vector<bool> in_box(const Buffer<std::uint64_t>& cells, const Dims& dims, const IndexBox& box) {
  std::vector<bool> keep(cells.size());
  for (std::size_t t = 0; t < cells.size(); ++t) {
    std::int64_t c[3];
    decode_cell(cells[t], dims, c);
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside = inside && c[a] >= box.lo[a] && c[a] + 1 <= box.hi[a] - 1;
    keep[t] = inside;
  }
  return keep;
}

struct Mode {
  const char* name;
  ExtractOptions options;
};

std::vector<Mode> modes(double iso) {
  ExtractOptions no_repair = ExtractOptions::quality(iso);
  no_repair.repair = false;
  ExtractOptions normals = ExtractOptions::plain(iso);
  normals.normals = true;
  ExtractOptions transform = ExtractOptions::quality(iso);
  transform.macet = Macet::Transform;
  return {{"plain", ExtractOptions::plain(iso)},
          {"plain+normals", normals},
          {"quality --no-repair", no_repair},
          {"quality", ExtractOptions::quality(iso)},
          {"macet transform", transform}};
}

const std::vector<IndexBox> kBoxes = {
    {{0, 0, 0}, {98, 34, 34}},    // the whole volume
    {{10, 3, 5}, {61, 30, 22}},   // inside, off the brick lattice
    {{0, 0, 0}, {33, 17, 17}},    // a corner
    {{40, 2, 0}, {42, 34, 34}},   // one cell thick
    {{64, 16, 16}, {98, 34, 34}}, // on brick boundaries of 16 and 32
};

TEST(Region, BoxIsThePartOfTheWholeMesh) {
  const Volume volume = read_volume(std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz");
  for (const Mode& mode : modes(140.5)) {
    Buffer<std::uint64_t> cells;
    const Mesh whole = whole_mesh(volume.view(), mode.options, cells);
    for (const IndexBox& box : kBoxes) {
      SCOPED_TRACE(std::string(mode.name) + " box " + std::to_string(box.lo[0]) + ".." + std::to_string(box.hi[0]));
      ExtractOptions options = mode.options;
      options.box = box;
      const Mesh part = extract(volume.view(), options);
      const std::vector<bool> keep = in_box(cells, volume.dims, box);
      ASSERT_GT(std::count(keep.begin(), keep.end(), true), 0);
      EXPECT_TRUE(triangles_of(part) == triangles_of(whole, &keep));
      EXPECT_EQ(measure_quality(part).unreferenced_vertices, 0u);
      EXPECT_EQ(part.normals.size(), mode.options.normals ? part.positions.size() : 0u);
    }
  }
}

// A source that remembers the boxes read from it.
class RecordingSource final : public VolumeSource {
 public:
  explicit RecordingSource(const VolumeView& v) : inner_(view_source(v)) {}
  const VolumeInfo& info() const override { return inner_->info(); }
  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      reads_.push_back({lo, hi});
    }
    inner_->read_box(lo, hi, out);
  }
  std::vector<std::pair<Dims, Dims>> reads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return reads_;
  }

 private:
  std::unique_ptr<VolumeSource> inner_;
  mutable std::mutex mutex_;
  mutable std::vector<std::pair<Dims, Dims>> reads_;
};

TEST(Region, OutOfCoreEqualsInCoreAndReadsOnlyTheBox) {
  const Volume volume = read_volume(std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz");
  for (const Mode& mode : modes(140.5)) {
    for (const IndexBox& box : kBoxes) {
      SCOPED_TRACE(std::string(mode.name) + " box " + std::to_string(box.lo[0]) + ".." + std::to_string(box.hi[0]));
      ExtractOptions options = mode.options;
      options.box = box;
      const Mesh in_core = extract(volume.view(), options);
      for (const std::int64_t brick : {16, 32}) {
        RecordingSource source(volume.view());
        BrickOptions bricks;
        bricks.brick = brick;
        BrickStats stats;
        const Mesh bricked = extract_bricked(source, options, bricks, &stats);
        EXPECT_TRUE(triangles_of(bricked) == triangles_of(in_core)) << "brick " << brick;
        EXPECT_EQ(bricked.vertex_count(), in_core.vertex_count());
        // Every read meets the box grown by the repair margin and a halo sample.
        const std::int64_t reach = (options.repair ? ExtractOptions::kBoxRepairMargin : 0) + 2;
        for (const auto& [lo, hi] : source.reads())
          for (int a = 0; a < 3; ++a) {
            EXPECT_LE(lo[a], box.hi[a] - 1 + reach);
            EXPECT_GE(hi[a], box.lo[a] - reach);
          }
      }
    }
  }
}

TEST(Region, ReportCarriesTheBox) {
  const Volume volume = read_volume(std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz");
  ExtractOptions options = ExtractOptions::plain(140.5);
  options.box = IndexBox{{10, 3, 5}, {61, 30, 22}};
  ExtractReport report;
  extract_measured(volume.view(), options, report);
  EXPECT_THAT(report_json(report), HasSubstr("\"box\": {\n    \"hi\": [\n      61,\n      30,\n      22\n    ],"));
}

TEST(Region, BadBoxesAreRefused) {
  const Volume volume = read_volume(std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz");
  for (const IndexBox& box : {IndexBox{{0, 0, 0}, {99, 34, 34}}, IndexBox{{-1, 0, 0}, {10, 10, 10}},
                              IndexBox{{5, 5, 5}, {6, 10, 10}}, IndexBox{{5, 5, 5}, {4, 10, 10}}}) {
    ExtractOptions options = ExtractOptions::plain(140.5);
    options.box = box;
    EXPECT_THAT(error_of([&] { extract(volume.view(), options); }, ErrorCode::InvalidArgument),
                HasSubstr("must hold at least two samples"));
    error_of([&] { extract_bricked(*view_source(volume.view()), options); }, ErrorCode::InvalidArgument);
  }
  ExtractOptions tets = ExtractOptions::plain(140.5, Cell::Kuhn);
  tets.box = IndexBox{{0, 0, 0}, {10, 10, 10}};
  error_of([&] { extract(volume.view(), tets); }, ErrorCode::Unsupported);
}

}  // namespace
}  // namespace eg
