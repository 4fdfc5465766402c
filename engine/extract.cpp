// The public extraction entry point: validates options and runs the kernel.
#include <cmath>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/extract_params.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"
#include "engine/orientation.h"
#include "engine/repair.h"
#include "engine/sample_field.h"

namespace eg {

MarchingCubesParams kernel_params(const ExtractOptions& options) {
  if (options.threads < 0) throw Error(ErrorCode::InvalidArgument, "threads must be 0 (all) or positive");
  MarchingCubesParams params;
  params.isovalue = options.isovalue;
  params.normals = options.normals;
  params.face_groups = options.face_groups;
  params.table = &case_table(options.table);
  params.threads = options.threads;
  params.progress = options.progress;
  if (!(options.displace >= 0 && options.displace < 1))
    throw Error(ErrorCode::InvalidArgument, "the displacement gain must be in [0, 1)");
  if (!(options.macet_max_move > 0) || !std::isfinite(options.macet_max_move))
    throw Error(ErrorCode::InvalidArgument, "the Macet move limit must be a positive number of cells");
  params.cut.gain = options.displace;
  params.cut.macet = options.macet;
  params.cut.max_move = options.macet_max_move;
  if (!(options.macet_strength > 0 && options.macet_strength <= 1))
    throw Error(ErrorCode::InvalidArgument, "the Macet strength must be in (0, 1]");
  params.cut.strength = options.macet_strength;
  params.stats = options.stats;
  return params;
}

namespace {

// The mesh in the volume's axis-aligned frame, origin + index * spacing.
Mesh extract_in_frame(const VolumeView& volume, const ExtractOptions& options) {
  MarchingCubesParams params = kernel_params(options);
  const RepairParams repair = repair_params(options);
  if (options.cell != Cell::Cube)  // Marching Tetrahedra (engine/marching_tetrahedra.h)
    return marching_tetrahedra(volume, {options.cell, params.isovalue, params.normals, params.face_groups,
                                        params.threads, params.cut, params.progress, params.stats});
  if (!options.repair) return marching_cubes(volume, params);
  Buffer<std::uint64_t> vertex_edges, triangle_cells;  // what the repair pass needs of the kernel
  params.vertex_edges = &vertex_edges;
  params.triangle_cells = &triangle_cells;
  Mesh mesh = marching_cubes(volume, params);
  const ExtractStats::Repair done = repair_mesh(mesh, vertex_edges, triangle_cells, *params.table, params.isovalue,
                                                params.cut, *view_sample_field(volume), repair);
  if (params.stats) params.stats->repair = done;
  return mesh;
}

}  // namespace

Mesh extract(const VolumeView& volume, const ExtractOptions& options) {
  Mesh mesh = extract_in_frame(volume, options);
  Orientation(volume.origin, volume.direction, /*reverse=*/false).apply(mesh);  // orientation: to world space
  return mesh;
}

RepairParams repair_params(const ExtractOptions& options) {
  RepairParams p;
  if (!options.repair) return p;
  if (options.cell != Cell::Cube)
    throw Error(ErrorCode::Unsupported, "the repair pass works on cube cells only (use --cell cube or no repair)");
  if (!(options.repair_threshold > 0 && options.repair_threshold <= 1))
    throw Error(ErrorCode::InvalidArgument, "the repair threshold must be in (0, 1]");
  if (options.repair_passes < 1) throw Error(ErrorCode::InvalidArgument, "the repair needs at least one pass");
  p.threshold = options.repair_threshold;
  p.passes = options.repair_passes;
  p.threads = options.threads;
  return p;
}

const char* version() noexcept { return EG_VERSION; }

}  // namespace eg
