// The voxel data of a volume file, shared by every format: read N bytes from a file
// offset, raw or through zlib (gzip or zlib stream), then convert to native byte order.
// Sizes are checked against the file before the buffer is allocated, once, at its final
// size.
#pragma once

#include <cstdint>
#include <string>

#include "edgegroups/edgegroups.h"

namespace eg::io {

enum class Compression { None, Deflate };  // Deflate: a gzip or zlib stream

inline constexpr std::int64_t kPayloadAtEnd = -1;  // the payload is the last bytes of the file

struct Payload {
  std::string path;         // the data file
  std::int64_t offset = 0;  // where the payload starts, or kPayloadAtEnd (uncompressed only)
  std::int64_t skip = 0;    // decompressed bytes to discard first (NRRD byte skip with gzip)
  Compression compression = Compression::None;
  bool big_endian = false;
  bool exact = false;  // extra data after the voxels is an error (headerless raw)
};

// X*Y*Z*voxel_size(type). Throws Error(InvalidInput) naming `path` (where the dims came
// from) if a dim is not positive or the product overflows.
std::int64_t volume_bytes(const std::string& path, const Dims& dims, VoxelType type);

// Fills volume.bytes with the voxels of a volume.dims x volume.type volume; throws Error
// naming payload.path.
void read_payload(const Payload& payload, Volume& volume);

}  // namespace eg::io
