// eg::extract: the in-core entry point. It owns the one oneTBB arena the kernels and the
// repair pass run in (engine/ never makes one).
#include <tbb/task_arena.h>

#include "edgegroups/edgegroups.h"
#include "engine/extract_options.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"
#include "engine/orientation.h"
#include "engine/repair.h"
#include "engine/sample_field.h"

namespace eg {

Mesh extract(const VolumeView& volume, const ExtractOptions& options, ExtractStats* stats) {
  volume.validate();
  ExtractionPlan plan = plan_extraction(options);
  ExtractStats guards;
  tbb::task_arena arena(plan.threads);
  // The mesh in the volume's axis-aligned frame, origin + index * spacing.
  auto in_frame = [&] {
    if (plan.cell != Cell::Cube) {  // Marching Tetrahedra (engine/marching_tetrahedra.h)
      plan.tets.progress = options.progress;
      plan.tets.stats = &guards;
      return marching_tetrahedra(volume, plan.tets);
    }
    MarchingCubesParams& params = plan.cubes;
    params.progress = options.progress;
    params.stats = &guards;
    if (!plan.repair) return marching_cubes(volume, params);
    // The kernel rates its triangles and keeps its row bookkeeping, so the pass finds
    // the bad cells and their neighbours without per-vertex keys.
    Buffer<std::uint64_t> bad_cells;
    std::shared_ptr<const BoxRows> rows;
    params.bad_cells = &bad_cells;
    params.bad_threshold = plan.repair_params.threshold;
    params.rows_out = &rows;
    Mesh m = marching_cubes(volume, params);
    const std::unique_ptr<RepairMesh> target = kernel_repair_mesh(m, rows, *params.table, Dims{0, 0, 0});
    guards.repair = repair_mesh(*target, std::vector<std::uint64_t>(bad_cells.begin(), bad_cells.end()),
                                *params.table, params.isovalue, params.cut, *view_sample_field(volume),
                                plan.repair_params);
    compact_unreferenced(m);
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
