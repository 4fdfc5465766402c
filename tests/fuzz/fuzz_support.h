// What the fuzz harnesses (tests/fuzz/fuzz_*.cpp) share. Each harness defines
// LLVMFuzzerTestOneInput: libFuzzer calls it in the fuzz build (`make fuzz`), and
// replay_main.cpp calls it for every file of the harness's corpus in the normal build
// (the fuzz_regression ctest tests). An input may make a reader throw eg::Error, never
// anything else: crashes, sanitizer reports, other exceptions and huge allocations are
// what fuzzing looks for.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "edgegroups/edgegroups.h"

namespace eg::fuzz {

// A scratch directory for the process (removed at exit), where harnesses write their
// input as files for the readers that take paths.
inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    char templ[] = "/tmp/eg_fuzz_XXXXXX";
    const char* made = ::mkdtemp(templ);
    if (!made) std::abort();
    static std::string path = made;
    std::atexit([] { (void)std::system(("rm -rf '" + path + "'").c_str()); });
    return path;
  }();
  return dir;
}

// Writes bytes to scratch_dir()/name, replacing what was there; returns the path.
inline std::string write_scratch(const std::string& name, std::string_view bytes) {
  const std::string path = scratch_dir() + "/" + name;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) std::abort();
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) std::abort();
    done += std::size_t(n);
  }
  ::close(fd);
  return path;
}

inline void remove_scratch(const std::string& name) { ::unlink((scratch_dir() + "/" + name).c_str()); }

// Runs f; an eg::Error is an accepted outcome (bad input, reported properly). Its
// message must be one line, but for `path` where it quotes it (a name the caller gave,
// which may hold any byte; the CLI escapes it when printing).
template <class F>
void expect_only_errors(F&& f, std::string_view path = {}) {
  try {
    f();
  } catch (const Error& e) {
    std::string m = e.what();
    if (!path.empty())
      for (std::size_t at = m.find(path); at != std::string::npos; at = m.find(path, at)) m.erase(at, path.size());
    if (m.find('\n') != std::string::npos) std::abort();  // messages are one line
  }
}

// Splits an input at the first occurrence of `mark` (the part after it is empty when
// there is none).
inline std::pair<std::string_view, std::string_view> split_at(std::string_view in, std::string_view mark) {
  const std::size_t at = in.find(mark);
  if (at == std::string_view::npos) return {in, {}};
  return {in.substr(0, at), in.substr(at + mark.size())};
}

// Reads every sample of a source whose volume is small, box by box in a few pieces (the
// way the pipeline reads bricks).
inline void read_all_boxes(const VolumeSource& source, std::int64_t max_voxels = std::int64_t(1) << 21) {
  const Dims& d = source.info().dims;
  if (double(d[0]) * double(d[1]) * double(d[2]) > double(max_voxels)) return;
  Buffer<unsigned char> out;
  const std::int64_t step = 24;
  for (std::int64_t z = 0; z < d[2]; z += step)
    for (std::int64_t y = 0; y < d[1]; y += step)
      for (std::int64_t x = 0; x < d[0]; x += step)
        source.read_box({x, y, z}, {std::min(x + step, d[0] - 1), std::min(y + step, d[1] - 1), std::min(z + step, d[2] - 1)},
                        out);
}

}  // namespace eg::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
