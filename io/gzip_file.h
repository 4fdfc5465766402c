// Streaming decompression of a gzip or zlib stream stored in a file, starting at a byte
// offset (attached NRRD headers and MetaImage .mha files put the stream after a text
// header, which gzopen cannot skip, and MetaImage uses bare zlib streams). The format is
// detected from the stream's first bytes; concatenated gzip members are read as one
// stream and trailing non-gzip bytes are ignored, as gzip(1) and gzread do.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

namespace eg::io {

class GzipFile {
 public:
  // Throws Error(IoError) if the file cannot be opened or positioned.
  GzipFile(const std::string& path, std::int64_t offset);
  ~GzipFile();
  GzipFile(const GzipFile&) = delete;
  GzipFile& operator=(const GzipFile&) = delete;

  // Decompresses up to n bytes into dst straight from zlib (no extra copy). Returns fewer
  // than n only at the end of the data. Throws Error(InvalidInput) on corrupt or
  // truncated data, Error(IoError) on read errors.
  std::size_t read(void* dst, std::size_t n);
  // Decompresses and discards up to n bytes; returns how many there were.
  std::int64_t skip(std::int64_t n);

  // Bytes of compressed input from the offset to the end of the file.
  std::int64_t compressed_size() const { return compressed_size_; }

 private:
  bool refill();  // false at end of file
  [[noreturn]] void fail_corrupt(const char* what) const;

  std::string path_;
  std::FILE* file_ = nullptr;
  std::int64_t compressed_size_ = 0;
  struct Stream;
  std::unique_ptr<Stream> stream_;
};

// Deflate cannot expand data by more than about 1032:1, so a header that claims more
// voxels than this many bytes per compressed byte is lying; checked before allocating.
inline constexpr std::int64_t kMaxDeflateRatio = 1032;

}  // namespace eg::io
