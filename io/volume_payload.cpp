#include "io/volume_payload.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>

#include "io/gzip_file.h"
#include "io/volume_error.h"

namespace eg::io {

namespace {

std::string layout(const Dims& d, VoxelType type) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]) + " " +
         voxel_type_name(type);
}

// Closes the file on every path out, including throws.
struct FileCloser {
  std::FILE* f;
  ~FileCloser() {
    if (f) std::fclose(f);
  }
};

void read_uncompressed(const Payload& p, std::int64_t bytes, const std::string& what, Volume& v) {
  std::FILE* f = std::fopen(p.path.c_str(), "rb");
  if (!f) fail(ErrorCode::IoError, p.path, "cannot open: " + errno_text(errno));
  FileCloser closer{f};
  struct stat st {};
  if (::fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode))
    fail(ErrorCode::IoError, p.path, "cannot read: not a regular file");
  const std::int64_t size = st.st_size;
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
  if (fseeko(f, offset, SEEK_SET) != 0)
    fail(ErrorCode::IoError, p.path,
         "cannot seek to byte " + std::to_string(offset) + ": " + errno_text(errno));

  v.bytes.resize(static_cast<std::size_t>(bytes));
  const std::size_t got = std::fread(v.bytes.data(), 1, v.bytes.size(), f);
  if (got != v.bytes.size())
    fail(ErrorCode::IoError, p.path,
         "read error after " + std::to_string(got) + " of " + std::to_string(bytes) +
             " bytes: " + (std::ferror(f) ? errno_text(errno) : std::string("file shrank while reading")));
}

void read_compressed(const Payload& p, std::int64_t bytes, const std::string& what, Volume& v) {
  GzipFile gz(p.path, p.offset);
  // A hostile header must not make us allocate more than the stream can possibly hold.
  std::int64_t total = 0;
  if (__builtin_add_overflow(bytes, p.skip, &total) || total / kMaxDeflateRatio > gz.compressed_size())
    fail(ErrorCode::InvalidInput, p.path,
         "dims " + what + " need " + std::to_string(bytes) + " bytes, more than the " +
             std::to_string(gz.compressed_size()) + " compressed bytes can hold");
  if (gz.skip(p.skip) < p.skip)
    fail(ErrorCode::InvalidInput, p.path,
         "decompressed data ends inside the " + std::to_string(p.skip) + " bytes to skip");

  v.bytes.resize(static_cast<std::size_t>(bytes));
  const std::size_t got = gz.read(v.bytes.data(), v.bytes.size());
  if (got < v.bytes.size())
    fail(ErrorCode::InvalidInput, p.path,
         "decompressed data is truncated: expected " + std::to_string(bytes) + " bytes (" + what + "), got " +
             std::to_string(got));
  // Decompress to the end even if extra bytes are allowed: that verifies the checksum.
  const std::int64_t extra = gz.skip(std::numeric_limits<std::int64_t>::max());
  if (p.exact && extra > 0)
    fail(ErrorCode::InvalidInput, p.path,
         "decompressed data is larger than expected: expected " + std::to_string(bytes) + " bytes (" + what +
             "), got " + std::to_string(bytes + extra) + "; check the dims and type");
}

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

void to_native_order(Volume& v, bool big_endian) {
  constexpr bool kHostBig = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
  if (big_endian == kHostBig) return;
  switch (voxel_size(v.type)) {
    case 2: swap_all<std::uint16_t>(v.bytes.data(), v.bytes.size()); break;
    case 4: swap_all<std::uint32_t>(v.bytes.data(), v.bytes.size()); break;
    case 8: swap_all<std::uint64_t>(v.bytes.data(), v.bytes.size()); break;
    default: break;  // single bytes have no order
  }
}

}  // namespace

std::int64_t volume_bytes(const std::string& path, const Dims& d, VoxelType type) {
  if (d[0] <= 0 || d[1] <= 0 || d[2] <= 0)
    fail(ErrorCode::InvalidInput, path,
         "dims must be positive, got " + std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " +
             std::to_string(d[2]));
  std::int64_t n = 0;
  if (__builtin_mul_overflow(d[0], d[1], &n) || __builtin_mul_overflow(n, d[2], &n) ||
      __builtin_mul_overflow(n, static_cast<std::int64_t>(voxel_size(type)), &n))
    fail(ErrorCode::InvalidInput, path, "dims " + layout(d, type) + " are absurd: the byte count overflows");
  return n;
}

void read_payload(const Payload& p, Volume& v) {
  const std::int64_t bytes = volume_bytes(p.path, v.dims, v.type);
  const std::string what = layout(v.dims, v.type);
  if (p.compression == Compression::None)
    read_uncompressed(p, bytes, what, v);
  else
    read_compressed(p, bytes, what, v);
  to_native_order(v, p.big_endian);
}

}  // namespace eg::io
