// The voxel data of a volume file, shared by every format: read N bytes from a file
// offset, raw or through zlib (gzip or zlib stream), then convert to native byte order.
// Sizes are checked against the file before the buffer is allocated, once, at its final
// size. PayloadStream reads the same bytes front to back in pieces (io/volume_slabs.h),
// so a volume larger than memory can be converted.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "edgegroups/edgegroups.h"

namespace eg::io {

class GzipFile;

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

// "X x Y x Z type", for messages.
std::string layout_text(const Dims& dims, VoxelType type);

// Where the `bytes` voxel bytes of an uncompressed payload start in its file of
// `file_size` bytes (resolves kPayloadAtEnd). Throws Error(InvalidInput) naming
// payload.path if the file is too short, or too long for an exact payload; `what` is
// layout_text of the volume.
std::int64_t uncompressed_offset(const Payload& payload, std::int64_t file_size, std::int64_t bytes,
                                 const std::string& what);

// Swaps n bytes of `type` voxels in place from the file's byte order to the host's.
void to_native_order(unsigned char* data, std::size_t n, VoxelType type, bool big_endian);

// Fills volume.bytes with the voxels of a volume.dims x volume.type volume; throws Error
// naming payload.path. `progress` (optional) sees the fraction read; false cancels.
void read_payload(const Payload& payload, Volume& volume, const ProgressCallback& progress = {});

// The voxels of a payload, read front to back in pieces of any size, in native byte
// order. Construction checks what can be checked before reading (file size, sizes a
// compressed stream cannot hold) and throws as read_payload does.
class PayloadStream {
 public:
  PayloadStream(const Payload& payload, const Dims& dims, VoxelType type);
  ~PayloadStream();
  PayloadStream(const PayloadStream&) = delete;
  PayloadStream& operator=(const PayloadStream&) = delete;

  // The next n bytes (a multiple of the voxel size). Throws Error(InvalidInput) naming
  // the file if its data ends first, Error(IoError) on read errors.
  void read(unsigned char* dst, std::size_t n);
  // After the last voxel: decompresses to the end (verifying the checksum) and rejects
  // extra data for an exact payload.
  void finish();

  std::int64_t total_bytes() const { return total_; }
  std::int64_t bytes_read() const { return done_; }

 private:
  Payload payload_;
  VoxelType type_;
  std::int64_t total_ = 0;
  std::int64_t done_ = 0;
  std::string what_;
  std::FILE* file_ = nullptr;      // uncompressed payloads
  std::unique_ptr<GzipFile> gzip_;  // compressed payloads
};

}  // namespace eg::io
