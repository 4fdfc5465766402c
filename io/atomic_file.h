// Writing a file all-or-nothing: the bytes go to a temporary file in the target's
// directory (same file system, so the final rename is atomic) and replace the target only
// on commit(). A writer that throws half way leaves neither a partial target nor the
// temporary behind. Every failure is an eg::Error(IoError) with a one-line message such
// as "cannot write out/x.ply: directory does not exist".
//
// Nothing left behind, even when the process dies:
// - Where the file system has O_TMPFILE (ext4, xfs, btrfs, tmpfs) the temporary has no
//   name until commit() links it in (linkat through /proc/self/fd) and renames it over
//   the target: a crash or kill -9 leaves nothing (but in the instant between the two).
// - Elsewhere (or with EDGEGROUPS_NO_TMPFILE set in the environment: for file systems
//   whose O_TMPFILE misbehaves, and for tests) it is a hidden ".NAME.tmp-PID-N" beside
//   the target, listed in a signal-safe registry: remove_temporary_files() (called by
//   the CLI's SIGINT, SIGTERM and SIGHUP handlers, tools/cli_signals.h) unlinks every
//   one still open.
// Targets: a regular file is replaced; a symlink is replaced by the new file (what it
// pointed to is left alone, as rename(2) does); a directory, device, FIFO or socket is
// refused before anything is written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace eg::io {

class AtomicFile {
 public:
  // Creates the temporary file. Throws Error(IoError) if the directory is missing or
  // unwritable, or the target is a directory or not a regular file (a device or FIFO).
  explicit AtomicFile(std::string path);
  // Removes the temporary file unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Writes all bytes (retrying short writes). Throws Error(IoError), e.g. "disk full".
  void write(const void* data, std::size_t size);
  void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }
  // Overwrites bytes already written (a header patched once its counts are known).
  void write_at(std::uint64_t offset, std::string_view bytes);
  // Appends everything written to `scratch` so far.
  void append(const class ScratchFile& scratch);

  // Flushes to disk (fsync), closes and renames the temporary file over the target.
  void commit();

  const std::string& path() const noexcept { return path_; }

 private:
  [[noreturn]] void fail(int err) const;
  void discard() noexcept;

  std::string path_;
  std::string temp_path_;  // the named temporary, or (O_TMPFILE) the name commit() links it to
  int fd_ = -1;
  bool anonymous_ = false;  // O_TMPFILE: no name until commit()
  int registry_slot_ = -1;  // where temp_path_ is listed for remove_temporary_files()
  bool committed_ = false;
};

// Unlinks every named temporary of an AtomicFile still open in the process. Only
// async-signal-safe calls: for signal handlers, which then end the process.
void remove_temporary_files() noexcept;

// A nameless temporary file in the directory of `path` (the file system the target is
// on, which may have more room than /tmp): bytes a streaming writer must hold back until
// it has written what comes before them in the target. The file has no name from the
// start (O_TMPFILE, or unlinked right after creation), so no exit, crash or error leaves
// it behind. Errors name `path`, the file the scratch is for.
class ScratchFile {
 public:
  explicit ScratchFile(std::string path);
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  void write(const void* data, std::size_t size);
  std::uint64_t size() const noexcept { return size_; }

 private:
  friend class AtomicFile;
  [[noreturn]] void fail(int err) const;

  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace eg::io
