// Box reads straight from an uncompressed volume file: one pread per run of contiguous
// rows (a box as wide as the volume reads whole slabs at once). pread keeps no file
// position, so concurrent calls need no lock.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/volume_error.h"
#include "io/volume_sources.h"

namespace eg::io {

namespace {

class RawSource final : public VolumeSource {
 public:
  RawSource(const VolumeFile& file) : info_(file.info), payload_(file.payload) {
    fd_ = ::open(payload_.path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) fail(ErrorCode::IoError, payload_.path, "cannot open: " + errno_text(errno));
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd_);
      fail(ErrorCode::IoError, payload_.path, "cannot read: not a regular file");
    }
    try {
      const std::int64_t bytes = volume_bytes(payload_.path, info_.dims, info_.type);
      offset_ = uncompressed_offset(payload_, st.st_size, bytes, layout_text(info_.dims, info_.type));
    } catch (...) {
      ::close(fd_);
      throw;
    }
  }
  ~RawSource() override { ::close(fd_); }

  const VolumeInfo& info() const override { return info_; }

  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    const Dims n = checked_box(info_, lo, hi);
    const std::int64_t vs = std::int64_t(voxel_size(info_.type));
    const Dims& d = info_.dims;
    out.resize(static_cast<std::size_t>(n[0] * n[1] * n[2] * vs));
    // Rows that are contiguous in the file are read together: whole rows of whole slices.
    const bool full_rows = n[0] == d[0];
    const bool full_slices = full_rows && n[1] == d[1];
    const std::int64_t run_rows = full_slices ? n[1] * n[2] : full_rows ? n[1] : 1;
    unsigned char* dst = out.data();
    // A narrow box (a brick) would cost one system call per row; instead each slice's
    // rows are read with the file bytes between them in one call when those are at most
    // kMaxGapFactor times the bytes wanted. The page cache holds whole pages anyway, so
    // that reads no more from disk.
    constexpr std::int64_t kMaxGapFactor = 64;
    const std::int64_t span = ((n[1] - 1) * d[0] + n[0]) * vs;
    if (!full_rows && n[1] > 1 && span <= kMaxGapFactor * n[0] * n[1] * vs) {
      thread_local Buffer<unsigned char> slice;
      slice.resize(static_cast<std::size_t>(span));
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
        read_at(slice.data(), span, offset_ + ((z * d[1] + lo[1]) * d[0] + lo[0]) * vs);
        for (std::int64_t y = 0; y < n[1]; ++y, dst += n[0] * vs)
          std::memcpy(dst, slice.data() + y * d[0] * vs, static_cast<std::size_t>(n[0] * vs));
      }
      to_native_order(out.data(), out.size(), info_.type, payload_.big_endian);
      return;
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
      for (std::int64_t y = lo[1]; y <= hi[1]; y += run_rows) {
        const std::int64_t bytes = n[0] * run_rows * vs;
        read_at(dst, bytes, offset_ + ((z * d[1] + y) * d[0] + lo[0]) * vs);
        dst += bytes;
      }
      if (full_slices) break;
    }
    to_native_order(out.data(), out.size(), info_.type, payload_.big_endian);
  }

 private:
  void read_at(unsigned char* dst, std::int64_t bytes, std::int64_t offset) const {
    while (bytes > 0) {
      const ssize_t got = ::pread(fd_, dst, static_cast<std::size_t>(bytes), static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) fail(ErrorCode::IoError, payload_.path, "read error at byte " + std::to_string(offset) + ": " + errno_text(errno));
      if (got == 0)
        fail(ErrorCode::InvalidInput, payload_.path,
             "file is truncated: it ends at byte " + std::to_string(offset) + " inside the voxel data (it shrank after opening)");
      dst += got;
      offset += got;
      bytes -= got;
    }
  }

  VolumeInfo info_;
  Payload payload_;
  int fd_ = -1;
  std::int64_t offset_ = 0;
};

}  // namespace

std::unique_ptr<VolumeSource> open_raw_source(const std::string& path, const VolumeFile& file) {
  if (file.payload.compression != Compression::None)
    fail(ErrorCode::Unsupported, path,
         "gzip-compressed volumes cannot be read box by box; convert with `edgegroups brick`");
  return std::make_unique<RawSource>(file);
}

}  // namespace eg::io
