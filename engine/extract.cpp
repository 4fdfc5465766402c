// The public extraction entry point: validates options and runs the kernel.
#include <cmath>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/marching_cubes.h"
#include "engine/marching_tetrahedra.h"

namespace eg {

Mesh extract(const VolumeView& volume, const ExtractOptions& options) {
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
  if (options.cell != Cell::Cube)  // Marching Tetrahedra (engine/marching_tetrahedra.h)
    return marching_tetrahedra(volume, {options.cell, params.isovalue, params.normals, params.face_groups,
                                        params.threads, params.cut, params.progress, params.stats});
  return marching_cubes(volume, params);
}

const char* version() noexcept { return EG_VERSION; }

}  // namespace eg
