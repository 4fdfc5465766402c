#include "io/gzip_file.h"

#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <new>

#include "io/volume_error.h"

namespace eg::io {

namespace {
constexpr std::size_t kInputSize = std::size_t(1) << 20;  // large reads: few syscalls
constexpr std::size_t kMaxChunk = std::size_t(1) << 30;   // z_stream counts are 32-bit
}  // namespace

struct GzipFile::Stream {
  z_stream zs{};
  std::unique_ptr<unsigned char[]> input{new unsigned char[kInputSize]};
  bool in_member = false;  // inside a gzip member / zlib stream (its end not seen yet)
  bool done = false;       // no more data
  int members = 0;         // completed members
};

GzipFile::GzipFile(const std::string& path, std::int64_t offset) : path_(path), stream_(new Stream) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
  struct stat st {};
  if (::fstat(fileno(file_), &st) != 0 || S_ISDIR(st.st_mode)) {
    std::fclose(file_);
    fail(ErrorCode::IoError, path, "cannot read: is a directory");
  }
  compressed_size_ = std::max<std::int64_t>(0, std::int64_t(st.st_size) - offset);
  if (fseeko(file_, offset, SEEK_SET) != 0) {
    std::fclose(file_);
    fail(ErrorCode::IoError, path,
         "cannot seek to byte " + std::to_string(offset) + ": " + errno_text(errno));
  }
  // 15 + 32: a 32 KiB window and automatic gzip / zlib header detection.
  if (inflateInit2(&stream_->zs, 15 + 32) != Z_OK) {
    std::fclose(file_);
    throw std::bad_alloc();
  }
}

GzipFile::~GzipFile() {
  inflateEnd(&stream_->zs);
  std::fclose(file_);
}

bool GzipFile::refill() {
  z_stream& zs = stream_->zs;
  unsigned char* in = stream_->input.get();
  if (zs.avail_in > 0) std::memmove(in, zs.next_in, zs.avail_in);  // keep unread bytes
  const std::size_t got = std::fread(in + zs.avail_in, 1, kInputSize - zs.avail_in, file_);
  if (got == 0 && std::ferror(file_)) fail(ErrorCode::IoError, path_, "read error: " + errno_text(errno));
  zs.next_in = in;
  zs.avail_in += static_cast<uInt>(got);
  return got > 0;
}

void GzipFile::fail_corrupt(const char* what) const {
  fail(ErrorCode::InvalidInput, path_, std::string("corrupt compressed data (zlib: ") + what + ")");
}

std::size_t GzipFile::read(void* dst, std::size_t n) {
  Stream& s = *stream_;
  z_stream& zs = s.zs;
  auto* out = static_cast<unsigned char*>(dst);
  std::size_t done = 0;
  while (done < n && !s.done) {
    if (!s.in_member) {
      // Between members: another gzip member follows only if its magic is there.
      while (zs.avail_in < 2 && refill()) {
      }
      if (s.members == 0 && zs.avail_in == 0)
        fail(ErrorCode::InvalidInput, path_, "compressed data is empty");
      if (s.members > 0) {
        if (zs.avail_in < 2 || zs.next_in[0] != 0x1f || zs.next_in[1] != 0x8b) {
          s.done = true;  // end of data (trailing bytes, if any, are ignored)
          break;
        }
        inflateReset(&zs);
      }
      s.in_member = true;
    }
    if (zs.avail_in == 0 && !refill())
      fail(ErrorCode::InvalidInput, path_, "compressed data is truncated (unexpected end of file)");
    zs.next_out = out + done;
    zs.avail_out = static_cast<uInt>(std::min(n - done, kMaxChunk));
    const int ret = inflate(&zs, Z_NO_FLUSH);
    done = static_cast<std::size_t>(zs.next_out - out);
    switch (ret) {
      case Z_OK:
      case Z_BUF_ERROR:  // needs more input: the loop refills
        break;
      case Z_STREAM_END:
        s.in_member = false;
        ++s.members;
        break;
      case Z_NEED_DICT: fail_corrupt("needs a preset dictionary");
      case Z_MEM_ERROR: throw std::bad_alloc();
      default: fail_corrupt(zs.msg ? zs.msg : "error");
    }
  }
  return done;
}

std::int64_t GzipFile::skip(std::int64_t n) {
  std::unique_ptr<unsigned char[]> scratch(new unsigned char[kInputSize]);
  std::int64_t skipped = 0;
  while (skipped < n) {
    const auto want = static_cast<std::size_t>(std::min<std::int64_t>(n - skipped, kInputSize));
    const std::size_t got = read(scratch.get(), want);
    skipped += static_cast<std::int64_t>(got);
    if (got < want) break;
  }
  return skipped;
}

}  // namespace eg::io
