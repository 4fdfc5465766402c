#include "io/pread_streambuf.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include "io/volume_error.h"

namespace eg::io {

PreadStreambuf::PreadStreambuf(int fd, std::int64_t file_size, std::string path)
    : fd_(fd), path_(std::move(path)), limit_(file_size) {
  setg(nullptr, nullptr, nullptr);
}

void PreadStreambuf::window(std::int64_t begin, std::int64_t end) {
  begin_ = std::max<std::int64_t>(0, begin);
  limit_ = std::max(begin_, end);
  fill(begin_, limit_ - begin_);
}

void PreadStreambuf::fill(std::int64_t at, std::int64_t n) {
  n = std::max<std::int64_t>(0, std::min(n, limit_ - at));
  buffer_.resize(std::size_t(n));
  std::int64_t done = 0;
  while (done < n) {
    const ssize_t got = ::pread(fd_, buffer_.data() + done, std::size_t(n - done), off_t(at + done));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) fail(ErrorCode::IoError, path_, "cannot read: " + errno_text(errno));
    if (got == 0) break;  // the file shrank under us: the rest reads as end of file
    done += got;
  }
  buffer_.resize(std::size_t(done));
  base_ = at;
  char* b = buffer_.data();
  setg(b, b, b + done);
}

PreadStreambuf::int_type PreadStreambuf::underflow() {
  if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
  const std::int64_t next = base_ + (egptr() - eback());
  if (next >= limit_) return traits_type::eof();
  fill(next, kChunk);
  return gptr() < egptr() ? traits_type::to_int_type(*gptr()) : traits_type::eof();
}

PreadStreambuf::pos_type PreadStreambuf::seekoff(off_type off, std::ios_base::seekdir dir,
                                                 std::ios_base::openmode which) {
  const std::int64_t here = base_ + (gptr() - eback());
  const std::int64_t origin = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? here : limit_;
  return seekpos(pos_type(off_type(origin + off)), which);
}

PreadStreambuf::pos_type PreadStreambuf::seekpos(pos_type pos, std::ios_base::openmode which) {
  const std::int64_t p = std::int64_t(off_type(pos));
  if (!(which & std::ios_base::in) || p < begin_ || p > limit_) return pos_type(off_type(-1));
  if (p >= base_ && p <= base_ + (egptr() - eback())) {
    setg(eback(), eback() + (p - base_), egptr());
  } else {
    base_ = p;  // nothing buffered: the next read fills from p
    setg(buffer_.data(), buffer_.data(), buffer_.data());
  }
  return pos;
}

}  // namespace eg::io
