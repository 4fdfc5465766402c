// The public extraction entry point: validates options and runs the kernel.
#include <cmath>

#include "edgegroups/edgegroups.h"
#include "engine/marching_cubes.h"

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
  return marching_cubes(volume, params);
}

const char* version() noexcept { return EG_VERSION; }

}  // namespace eg
