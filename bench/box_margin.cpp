// How wide the repair margin of a region of interest must be (ExtractOptions::box,
// kBoxRepairMargin): for random boxes of a volume, the triangles of the box's mesh when
// it is extracted with a margin of M cells, repaired and cropped (as eg::extract does),
// against the whole-volume repaired mesh's triangles in the box.
//
//   build/bench/box_margin VOLUME ISO [BOXES]     (default 40 boxes, margins 0 1 2 3 4 8)
//
// Prints one line per margin: triangles that differ, and in how many boxes.
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "engine/extract_options.h"
#include "engine/grid_keys.h"
#include "engine/marching_cubes.h"
#include "engine/mesh_crop.h"
#include "engine/repair.h"
#include "engine/sample_field.h"

using namespace eg;

namespace {

using Triangle = std::array<float, 9>;  // corners, rotated to start at the least one

std::multiset<Triangle> triangles(const Mesh& m, const Buffer<std::uint64_t>* cells = nullptr, const Dims* grid = nullptr,
                                  const IndexBox* box = nullptr) {
  std::multiset<Triangle> out;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    if (cells) {
      std::int64_t c[3];
      decode_cell((*cells)[t], *grid, c);
      bool inside = true;
      for (int a = 0; a < 3; ++a) inside = inside && c[a] >= box->lo[a] && c[a] <= box->hi[a] - 2;
      if (!inside) continue;
    }
    std::array<std::array<float, 3>, 3> c;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[k][a] = m.positions[3 * m.triangles[3 * t + k] + a];
    const int first = int(std::min_element(c.begin(), c.end()) - c.begin());
    Triangle tri;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) tri[3 * k + a] = c[(first + k) % 3][a];
    out.insert(tri);
  }
  return out;
}

// The kernel's mesh of `region` (the whole volume when null) after the repair pass, as
// eg::extract makes it, with each triangle's cell (the pass keeps triangles in their
// cells' slots).
Mesh repaired(const Volume& volume, const ExtractOptions& options, const SampleField& field, const BrickBox* region,
              Buffer<std::uint64_t>& cells) {
  ExtractionPlan plan = plan_extraction(options);
  MarchingCubesParams& p = plan.cubes;
  Buffer<std::uint64_t> bad;
  std::shared_ptr<const BoxRows> rows;
  p.bad_cells = &bad;
  p.bad_threshold = plan.repair_params.threshold;
  p.rows_out = &rows;
  p.triangle_cells = &cells;
  if (region) {
    p.grid = volume.dims;
    p.box_lo = region->lo;
    p.box_hi = region->hi;
  }
  Mesh m = marching_cubes(volume.view(), p);
  const std::unique_ptr<RepairMesh> target = kernel_repair_mesh(m, rows, *p.table, p.box_lo);
  repair_mesh(*target, std::vector<std::uint64_t>(bad.begin(), bad.end()), *p.table, p.isovalue, p.cut, field,
              plan.repair_params);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: box_margin VOLUME ISO [BOXES]\n");
    return 2;
  }
  try {
    const Volume volume = read_volume(argv[1]);
    const double iso = std::atof(argv[2]);
    const int boxes = argc > 3 ? std::atoi(argv[3]) : 40;
    const ExtractOptions options = ExtractOptions::quality(iso);
    const std::unique_ptr<SampleField> field = view_sample_field(volume.view());

    Buffer<std::uint64_t> cells;
    const Mesh whole = repaired(volume, options, *field, nullptr, cells);

    const std::vector<int> margins = {0, 1, 2, 3, 4, 8};
    std::vector<std::size_t> differ(margins.size(), 0);
    std::vector<int> boxes_differ(margins.size(), 0);
    std::size_t total = 0;
    std::mt19937 rng(7);
    for (int trial = 0; trial < boxes; ++trial) {
      IndexBox box;
      for (int a = 0; a < 3; ++a) {  // 8 to half the volume wide
        const std::int64_t n = volume.dims[a], length = 8 + std::int64_t(rng() % std::uint32_t(n / 2));
        box.lo[a] = std::int64_t(rng() % std::uint32_t(n - length));
        box.hi[a] = box.lo[a] + length;
      }
      const std::multiset<Triangle> expected = triangles(whole, &cells, &volume.dims, &box);
      total += expected.size();
      for (std::size_t i = 0; i < margins.size(); ++i) {
        BrickBox region;
        for (int a = 0; a < 3; ++a) {
          region.lo[a] = std::max<std::int64_t>(0, box.lo[a] - margins[i]);
          region.hi[a] = std::min<std::int64_t>(volume.dims[a] - 1, box.hi[a] - 1 + margins[i]);
        }
        Buffer<std::uint64_t> c;
        Mesh m = repaired(volume, options, *field, &region, c);
        Buffer<std::uint64_t> no_keys;
        const Dims crop_lo{box.lo[0], box.lo[1], box.lo[2]}, crop_hi{box.hi[0] - 2, box.hi[1] - 2, box.hi[2] - 2};
        crop_to_cells(m, no_keys, c, volume.dims, crop_lo, crop_hi);
        const std::multiset<Triangle> got = triangles(m);
        std::vector<Triangle> diff;
        std::set_symmetric_difference(expected.begin(), expected.end(), got.begin(), got.end(), std::back_inserter(diff));
        differ[i] += diff.size();
        boxes_differ[i] += !diff.empty();
      }
    }
    std::printf("%s at %g: %zu triangles in %d boxes\n", argv[1], iso, total, boxes);
    for (std::size_t i = 0; i < margins.size(); ++i)
      std::printf("  margin %d: %zu triangles differ, in %d boxes\n", margins[i], differ[i], boxes_differ[i]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "box_margin: %s\n", e.what());
    return 1;
  }
}
