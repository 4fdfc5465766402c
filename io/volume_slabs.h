// Reading a volume file front to back, a few z-slices at a time: what `edgegroups brick`
// needs to convert a volume larger than memory. Every format read_volume reads works
// (.raw, .raw.gz, .nrrd/.nhdr raw or gzip, .mhd/.mha raw or zlib); the header parsing is
// the readers' own (io/volume_formats.h), only the payload is read in pieces.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "edgegroups/edgegroups.h"
#include "io/volume_payload.h"

namespace eg::io {

class SlabReader {
 public:
  // Parses the header and checks what can be checked before reading (as read_volume;
  // same errors). Reads no voxels.
  static std::unique_ptr<SlabReader> open(const std::string& path, const ReadOptions& options = {});

  const VolumeInfo& info() const { return info_; }
  const std::string& path() const { return path_; }
  std::int64_t slice_bytes() const;      // X * Y * voxel size
  std::int64_t next_slice() const { return next_; }  // z of the next slice read_slices returns

  // The next `count` z-slices (fewer at the end of the volume), x fastest, native byte
  // order, into out (resized to fit; reuse it across calls to avoid page faults). After
  // the last slice the payload is checked for trailing data. Throws Error(InvalidInput)
  // naming the file if it is truncated or corrupt.
  void read_slices(std::int64_t count, Buffer<unsigned char>& out);
  // The same into caller memory of at least count * slice_bytes() bytes; returns the
  // number of slices read.
  std::int64_t read_slices(std::int64_t count, unsigned char* dst);

 private:
  SlabReader(std::string path, const VolumeInfo& info, const Payload& payload);

  std::string path_;
  VolumeInfo info_;
  PayloadStream stream_;
  std::int64_t next_ = 0;
};

}  // namespace eg::io
