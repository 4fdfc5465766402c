// The out-of-core policy for one memory limit (eg::BrickOptions, edgegroups.h): how it is
// shared between a source's tile cache and the bricks in flight, and which brick size a
// source suggests.
#include "edgegroups/edgegroups.h"

namespace eg {

// A quarter: in the default mode the repair pass's samples and its window of mesh slabs
// share the rest with the bricks in flight. On 1024^3 from .vdb with a 512M limit the
// default mode peaked at 609 MiB with half, 455 MiB with a quarter; plain mode read the
// same file bytes (326 MB) with either, and peaked at 203 instead of 319 MiB.
std::size_t BrickOptions::tile_cache_bytes(std::size_t memory_limit, int sources) noexcept {
  return memory_limit / 4 / std::size_t(sources > 1 ? sources : 1);
}

BrickOptions BrickOptions::for_source(const VolumeSource& source, std::size_t memory_limit,
                                      const VolumeSource* values) {
  BrickOptions o;
  // The brick size the file's ranges were stored for (edgegroups brick): no pass over the
  // volume to compute them.
  for (std::int64_t b : {64, 32})
    if (source.stored_ranges(b)) {
      o.brick = b;
      break;
    }
  const std::size_t cache = source.cache_bytes() + (values ? values->cache_bytes() : 0);
  o.memory_limit = memory_limit == 0 ? 0 : (memory_limit > cache ? memory_limit - cache : 1);
  o.values = values;
  return o;
}

}  // namespace eg
