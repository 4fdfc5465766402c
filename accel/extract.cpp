// eg::extract: the in-core entry point. It owns the one oneTBB arena the kernels and the
// repair pass run in (engine/ never makes one).
#include <tbb/task_arena.h>

#include <memory>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"
#include "engine/mesh_crop.h"
#include "engine/region_field.h"
#include "engine/repair.h"
#include "engine/sample_field.h"
#include "engine/staged_progress.h"

namespace eg {

// Stage weights of an extraction with the repair pass: the pass visits only the
// neighbourhoods of bad triangles (on Bonsai 0.04 s against 0.3 s of cells).
static constexpr double kCellsWeight = 0.9, kRepairWeight = 0.1;

Mesh extract(const VolumeView& volume, const ExtractOptions& options, ExtractStats* stats) {
  volume.validate();
  ExtractionPlan plan = plan_extraction(options);
  const BoxPlan box = plan_box(options, volume.dims);
  ExtractStats guards;
  tbb::task_arena arena(plan.threads);
  Mesh mesh = arena.execute([&] {
    if (plan.cell != Cell::Cube) {  // Marching Tetrahedra (engine/marching_tetrahedra.h)
      plan.tets.progress = options.progress;
      plan.tets.stats = &guards;
      return marching_tetrahedra(volume, plan.tets);
    }
    MarchingCubesParams& params = plan.cubes;
    params.stats = &guards;
    if (options.box) {  // the box's cells, with the samples around it for gradients and Macet
      params.grid = volume.dims;
      params.box_lo = box.lo;
      params.box_hi = box.hi;
    }
    if (!plan.repair) {
      params.progress = options.progress;
      return marching_cubes(volume, params);
    }
    StagedProgress progress(options.progress, {kCellsWeight, kRepairWeight});
    params.progress = progress.stage(0);
    Buffer<std::uint64_t> vertex_edges, triangle_cells;  // what the repair pass needs of the kernel
    params.vertex_edges = &vertex_edges;
    params.triangle_cells = &triangle_cells;
    Mesh m = marching_cubes(volume, params);
    const std::unique_ptr<SampleField> field = view_sample_field(volume);
    if (!options.box) {
      guards.repair = repair_mesh(m, vertex_edges, triangle_cells, *params.table, params.isovalue, params.cut,
                                  *field, plan.repair_params);
    } else {  // on the extracted region as a grid of its own, then cropped to the box
      const RegionField region(*field, box.lo, box.hi);
      region.to_region(vertex_edges, triangle_cells, volume.dims);
      guards.repair = repair_mesh(m, vertex_edges, triangle_cells, *params.table, params.isovalue, params.cut,
                                  region, plan.repair_params);
      if (box.crop)
        crop_to_cells(m, vertex_edges, triangle_cells, region.dims(), region.local(box.crop_lo), region.local(box.crop_hi));
    }
    progress.finish(1);
    return m;
  });
  if (stats) *stats = guards;
  return mesh;
}

const char* version() noexcept { return EG_VERSION; }

}  // namespace eg
