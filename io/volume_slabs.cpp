#include "io/volume_slabs.h"

#include <algorithm>

#include "io/volume_formats.h"

namespace eg::io {

SlabReader::SlabReader(std::string path, const VolumeInfo& info, const Payload& payload)
    : path_(std::move(path)), info_(info), stream_(payload, info.dims, info.type) {}

std::unique_ptr<SlabReader> SlabReader::open(const std::string& path, const ReadOptions& options) {
  const VolumeFile file = describe_volume(path, options);
  return std::unique_ptr<SlabReader>(new SlabReader(path, file.info, file.payload));
}

std::int64_t SlabReader::slice_bytes() const {
  return info_.dims[0] * info_.dims[1] * std::int64_t(voxel_size(info_.type));
}

std::int64_t SlabReader::read_slices(std::int64_t count, unsigned char* dst) {
  if (count < 0) throw Error(ErrorCode::InvalidArgument, "negative slice count");
  const std::int64_t n = std::min(count, info_.dims[2] - next_);
  if (n <= 0) return 0;
  stream_.read(dst, static_cast<std::size_t>(n * slice_bytes()));
  next_ += n;
  if (next_ == info_.dims[2]) stream_.finish();
  return n;
}

void SlabReader::read_slices(std::int64_t count, Buffer<unsigned char>& out) {
  const std::int64_t n = std::min(std::max<std::int64_t>(count, 0), info_.dims[2] - next_);
  out.resize(static_cast<std::size_t>(n * slice_bytes()));
  read_slices(count, out.data());
}

}  // namespace eg::io
