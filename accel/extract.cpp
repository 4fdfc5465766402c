// eg::extract: the in-core entry point. It owns the one oneTBB arena the kernels and the
// repair pass run in (engine/ never makes one).
#include <tbb/task_arena.h>

#include <memory>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"
#include "engine/mesh_crop.h"
#include "engine/orientation.h"
#include "engine/repair.h"
#include "engine/sample_field.h"
#include "engine/staged_progress.h"

namespace eg {

// Stage weights of an extraction with the repair pass: the pass visits only the
// neighbourhoods of bad triangles (on Bonsai about a sixth of the cells' time).
static constexpr double kCellsWeight = 0.85, kRepairWeight = 0.15;

Mesh extract(const VolumeView& volume, const ExtractOptions& options, ExtractStats* stats) {
  volume.validate();
  ExtractionPlan plan = plan_extraction(options);
  const BoxPlan box = plan_box(options, volume.dims);
  ExtractStats guards;
  tbb::task_arena arena(plan.threads);
  // The mesh in the volume's axis-aligned frame, origin + index * spacing.
  auto in_frame = [&] {
    if (plan.cell != Cell::Cube) {  // Marching Tetrahedra (engine/marching_tetrahedra.h)
      plan.tets.progress = options.progress;
      plan.tets.stats = stats ? &guards : nullptr;
      return marching_tetrahedra(volume, plan.tets);
    }
    MarchingCubesParams& params = plan.cubes;
    params.stats = stats ? &guards : nullptr;  // the guards' counts cost per vertex: only when asked for
    if (options.box) {  // the box's cells (and margin), with the samples around it for gradients and Macet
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
    // The kernel rates its triangles and keeps its row bookkeeping, so the pass finds
    // the bad cells and their neighbours without per-vertex keys.
    Buffer<std::uint64_t> bad_cells, triangle_cells;
    std::shared_ptr<const BoxRows> rows;
    params.bad_cells = &bad_cells;
    params.bad_threshold = plan.repair_params.threshold;
    params.rows_out = &rows;
    if (box.crop) params.triangle_cells = &triangle_cells;  // what the crop keeps (slots stay put in the pass)
    Mesh m = marching_cubes(volume, params);
    {
      const std::unique_ptr<RepairMesh> target = kernel_repair_mesh(m, rows, *params.table, params.box_lo);
      guards.repair = repair_mesh(*target, std::vector<std::uint64_t>(bad_cells.begin(), bad_cells.end()),
                                  *params.table, params.isovalue, params.cut, *view_sample_field(volume),
                                  plan.repair_params);
    }
    if (box.crop) {
      Buffer<std::uint64_t> no_keys;
      crop_to_cells(m, no_keys, triangle_cells, volume.dims, box.crop_lo, box.crop_hi);
    }
    // The pass re-triangulates cells with the same corners, so only NaN samples (whose
    // vertices the kernel left for this) and the crop leave vertices without triangles.
    if (box.crop || (rows && rows->any_nan())) compact_unreferenced(m);
    progress.finish(1);
    return m;
  };
  Mesh mesh = arena.execute([&] {
    Mesh m = in_frame();
    Orientation(volume.origin, volume.direction, /*reverse=*/false).apply(m);  // to world space (engine/orientation.h)
    return m;
  });
  if (stats) *stats = guards;
  return mesh;
}

const char* version() noexcept { return EG_VERSION; }

}  // namespace eg
