// A read-only, seekable std::streambuf over an open file descriptor that reads with
// pread. Several of them can share one descriptor from several threads (no shared file
// offset), and a seek inside the buffered bytes costs nothing. OpenVDB asks its stream
// for the position around every leaf it reads; a std::ifstream answers each of those
// with an lseek system call, which was half of the time spent reading a .vdb.
#pragma once

#include <cstdint>
#include <streambuf>
#include <string>
#include <string_view>
#include <vector>

namespace eg::io {

class PreadStreambuf : public std::streambuf {
 public:
  // `path` only names the file in errors. The descriptor stays owned by the caller.
  PreadStreambuf(int fd, std::int64_t file_size, std::string path);

  // Reads the bytes [begin, end) of the file with one pread and makes them the whole
  // stream: positions outside read as end of file, so a corrupt grid cannot run into
  // the next one. window(0, file_size) makes the whole file readable again, a chunk at
  // a time.
  void window(std::int64_t begin, std::int64_t end);
  // The bytes the last window() read (fewer than asked only if the file shrank).
  std::string_view bytes() const { return {buffer_.data(), buffer_.size()}; }

 protected:
  int_type underflow() override;
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override;
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override;

 private:
  // Reads [at, min(at + n, limit_)) into the buffer. Throws Error(IoError) on a read
  // error (the istream rethrows it when badbit is in its exceptions()).
  void fill(std::int64_t at, std::int64_t n);

  // Read ahead outside a window: what OpenVDB's walk over the grid descriptors reads at
  // each descriptor (a few hundred bytes, then a seek past the grid). At 64 KiB that walk
  // read 257 MB of a 1024^3 .vdb whose active tiles are 348 MB (strace); at 4 KiB, 16 MB.
  static constexpr std::int64_t kChunk = 4 << 10;
  int fd_;
  std::string path_;
  std::int64_t begin_ = 0, limit_ = 0;  // readable range of the file
  std::vector<char> buffer_;
  std::int64_t base_ = 0;  // file offset of eback()
};

}  // namespace eg::io
