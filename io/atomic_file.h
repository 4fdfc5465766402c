// Writing a file all-or-nothing: the bytes go to a temporary file in the target's
// directory (same file system, so the final rename is atomic) and replace the target only
// on commit(). A writer that throws half way leaves neither a partial target nor the
// temporary behind. Every failure is an eg::Error(IoError) with a one-line message such
// as "cannot write out/x.ply: directory does not exist".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace eg::io {

class AtomicFile {
 public:
  // Creates the temporary file. Throws Error(IoError) if the directory is missing or
  // unwritable, or the target is a directory.
  explicit AtomicFile(std::string path);
  // Removes the temporary file unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Writes all bytes (retrying short writes). Throws Error(IoError), e.g. "disk full".
  void write(const void* data, std::size_t size);
  void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }

  // Flushes to disk (fsync), closes and renames the temporary file over the target.
  void commit();

  const std::string& path() const noexcept { return path_; }

 private:
  [[noreturn]] void fail(int err) const;
  void discard() noexcept;

  std::string path_;
  std::string temp_path_;
  int fd_ = -1;
  bool committed_ = false;
};

}  // namespace eg::io
