#include "io/volume_payload.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>

#include "engine/progress.h"
#include "io/gzip_file.h"
#include "io/volume_error.h"

namespace eg::io {

namespace {

template <class U>
void swap_all(unsigned char* p, std::size_t n) {
  for (std::size_t i = 0; i < n; i += sizeof(U), p += sizeof(U)) {
    U u;
    std::memcpy(&u, p, sizeof(U));
    if constexpr (sizeof(U) == 2) u = __builtin_bswap16(u);
    if constexpr (sizeof(U) == 4) u = __builtin_bswap32(u);
    if constexpr (sizeof(U) == 8) u = __builtin_bswap64(u);
    std::memcpy(p, &u, sizeof(U));
  }
}

}  // namespace

std::string layout_text(const Dims& d, VoxelType type) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]) + " " +
         voxel_type_name(type);
}

std::int64_t uncompressed_offset(const Payload& p, std::int64_t size, std::int64_t bytes, const std::string& what) {
  const std::int64_t offset = p.offset == kPayloadAtEnd ? std::max<std::int64_t>(0, size - bytes) : p.offset;
  const std::int64_t available = std::max<std::int64_t>(0, size - offset);
  const std::string where = offset > 0 ? " after byte " + std::to_string(offset) : "";
  if (available < bytes)
    fail(ErrorCode::InvalidInput, p.path,
         "file is truncated: expected " + std::to_string(bytes) + " bytes of voxel data (" + what + ")" +
             where + ", got " + std::to_string(available));
  if (p.exact && available > bytes)
    fail(ErrorCode::InvalidInput, p.path,
         "file is larger than expected: expected " + std::to_string(bytes) + " bytes (" + what + "), got " +
             std::to_string(available) + "; check the dims and type");
  return offset;
}

void to_native_order(unsigned char* data, std::size_t n, VoxelType type, bool big_endian) {
  constexpr bool kHostBig = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
  if (big_endian == kHostBig) return;
  switch (voxel_size(type)) {
    case 2: swap_all<std::uint16_t>(data, n); break;
    case 4: swap_all<std::uint32_t>(data, n); break;
    case 8: swap_all<std::uint64_t>(data, n); break;
    default: break;  // single bytes have no order
  }
}

std::int64_t volume_bytes(const std::string& path, const Dims& d, VoxelType type) {
  if (d[0] <= 0 || d[1] <= 0 || d[2] <= 0)
    fail(ErrorCode::InvalidInput, path,
         "dims must be positive, got " + std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " +
             std::to_string(d[2]));
  std::int64_t n = 0;
  if (__builtin_mul_overflow(d[0], d[1], &n) || __builtin_mul_overflow(n, d[2], &n) ||
      __builtin_mul_overflow(n, static_cast<std::int64_t>(voxel_size(type)), &n))
    fail(ErrorCode::InvalidInput, path, "dims " + layout_text(d, type) + " are absurd: the byte count overflows");
  return n;
}

PayloadStream::PayloadStream(const Payload& p, const Dims& dims, VoxelType type)
    : payload_(p), type_(type), total_(volume_bytes(p.path, dims, type)), what_(layout_text(dims, type)) {
  if (p.compression == Compression::None) {
    file_ = std::fopen(p.path.c_str(), "rb");
    if (!file_) fail(ErrorCode::IoError, p.path, "cannot open: " + errno_text(errno));
    struct stat st {};
    if (::fstat(fileno(file_), &st) != 0 || !S_ISREG(st.st_mode)) {
      std::fclose(file_);
      fail(ErrorCode::IoError, p.path, "cannot read: not a regular file");
    }
    try {
      const std::int64_t offset = uncompressed_offset(p, st.st_size, total_, what_);
      if (fseeko(file_, offset, SEEK_SET) != 0)
        fail(ErrorCode::IoError, p.path, "cannot seek to byte " + std::to_string(offset) + ": " + errno_text(errno));
    } catch (...) {
      std::fclose(file_);
      throw;
    }
    return;
  }
  gzip_ = std::make_unique<GzipFile>(p.path, p.offset);
  // A hostile header must not make us allocate more than the stream can possibly hold.
  std::int64_t total = 0;
  if (__builtin_add_overflow(total_, p.skip, &total) || total / kMaxDeflateRatio > gzip_->compressed_size())
    fail(ErrorCode::InvalidInput, p.path,
         "dims " + what_ + " need " + std::to_string(total_) + " bytes, more than the " +
             std::to_string(gzip_->compressed_size()) + " compressed bytes can hold");
  if (gzip_->skip(p.skip) < p.skip)
    fail(ErrorCode::InvalidInput, p.path,
         "decompressed data ends inside the " + std::to_string(p.skip) + " bytes to skip");
}

PayloadStream::~PayloadStream() {
  if (file_) std::fclose(file_);
}

void PayloadStream::read(unsigned char* dst, std::size_t n) {
  if (done_ + std::int64_t(n) > total_)
    throw Error(ErrorCode::Internal, payload_.path + ": read past the end of the voxel data");
  if (file_) {
    const std::size_t got = std::fread(dst, 1, n, file_);
    if (got != n)
      fail(ErrorCode::IoError, payload_.path,
           "read error after " + std::to_string(done_ + std::int64_t(got)) + " of " + std::to_string(total_) +
               " bytes: " + (std::ferror(file_) ? errno_text(errno) : std::string("file shrank while reading")));
  } else {
    const std::size_t got = gzip_->read(dst, n);
    if (got < n)
      fail(ErrorCode::InvalidInput, payload_.path,
           "decompressed data is truncated: expected " + std::to_string(total_) + " bytes (" + what_ + "), got " +
               std::to_string(done_ + std::int64_t(got)));
  }
  done_ += std::int64_t(n);
  to_native_order(dst, n, type_, payload_.big_endian);
}

void PayloadStream::finish() {
  if (!gzip_) return;  // the file size was checked up front
  // Decompress to the end even if extra bytes are allowed: that verifies the checksum.
  const std::int64_t extra = gzip_->skip(std::numeric_limits<std::int64_t>::max());
  if (payload_.exact && extra > 0)
    fail(ErrorCode::InvalidInput, payload_.path,
         "decompressed data is larger than expected: expected " + std::to_string(total_) + " bytes (" + what_ +
             "), got " + std::to_string(total_ + extra) + "; check the dims and type");
}

void read_payload(const Payload& p, Volume& v, const ProgressCallback& progress) {
  PayloadStream stream(p, v.dims, v.type);
  v.bytes.resize(static_cast<std::size_t>(stream.total_bytes()));
  // In slices when someone watches (a whole number of voxels each).
  const std::size_t slice = progress ? (std::size_t(16) << 20) / voxel_size(v.type) * voxel_size(v.type) : v.bytes.size();
  ProgressReporter reporter(progress, double(v.bytes.size()));
  for (std::size_t at = 0; at < v.bytes.size(); at += slice) {
    const std::size_t n = std::min(slice, v.bytes.size() - at);
    stream.read(v.bytes.data() + at, n);
    if (!reporter.advance(double(n))) reporter.check();
  }
  stream.finish();
  reporter.finish();
}

}  // namespace eg::io
