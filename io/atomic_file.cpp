#include "io/atomic_file.h"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <utility>

#include "edgegroups/edgegroups.h"

namespace eg::io {

namespace {

std::string directory_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

bool is_directory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// The reason in a few words; errno texts are too vague for the common cases.
std::string describe(int err, const std::string& dir) {
  switch (err) {
    case ENOENT:
      // O_CREAT only fails with ENOENT for a missing directory, except on pseudo file
      // systems such as /proc that refuse new files.
      return is_directory(dir) ? "cannot create files in " + dir : "directory does not exist";
    case ENOTDIR: return dir + " is not a directory";
    case EACCES:
    case EPERM: return "permission denied";
    case EROFS: return "read-only file system";
    case ENOSPC:
    case EDQUOT: return "disk full";
    case EFBIG: return "file too large";
    case EISDIR: return "is a directory";
    default: return std::strerror(err);
  }
}

// Writes all bytes (retrying short writes); returns 0 or the errno of the failure.
int write_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    if (n == 0) return ENOSPC;  // no progress: the device took nothing
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

int pwrite_all(int fd, const void* data, std::size_t size, std::uint64_t offset) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, p, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    if (n == 0) return ENOSPC;
    p += n;
    offset += static_cast<std::uint64_t>(n);
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

// Distinguishes temporaries of concurrent writers in one process (the pid separates
// processes; O_EXCL catches anything else).
std::atomic<unsigned> temp_counter{0};

std::string temp_name(const std::string& path) {
  const std::string dir = directory_of(path);
  const std::string base = path.substr(path.find_last_of('/') + 1);
  return (dir == "/" ? "" : dir) + "/." + base + ".tmp-" + std::to_string(::getpid()) + "-" +
         std::to_string(temp_counter.fetch_add(1));
}

// The named temporaries open in this process, for remove_temporary_files() in a signal
// handler: fixed slots, claimed and released with atomics, no allocation. (More than
// kSlots at once go unlisted: they are still removed by the destructor on any exit but
// a signal.)
constexpr int kSlots = 64;
struct Slot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 listed
  char path[PATH_MAX];
};
Slot registry[kSlots];

int list_temporary(const std::string& path) {
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (!registry[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(registry[i].path, path.c_str(), path.size() + 1);
    registry[i].state.store(2);
    return i;
  }
  return -1;
}

void unlist_temporary(int& slot) {
  if (slot >= 0) registry[slot].state.store(0);
  slot = -1;
}

// Gives an O_TMPFILE descriptor the name `name` (which must not exist).
int link_anonymous(int fd, const std::string& name) {
  const std::string proc = "/proc/self/fd/" + std::to_string(fd);
  if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0) return 0;
  if (errno != ENOENT) return errno;
  // No /proc: AT_EMPTY_PATH works where the process may (CAP_DAC_READ_SEARCH).
  return ::linkat(fd, "", AT_FDCWD, name.c_str(), AT_EMPTY_PATH) == 0 ? 0 : errno;
}

}  // namespace

void remove_temporary_files() noexcept {
  for (Slot& s : registry)
    if (s.state.load() == 2) ::unlink(s.path);
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw Error(ErrorCode::InvalidArgument, "cannot write a file with an empty name");
  // Refuse early rather than after writing everything and failing the rename: a
  // directory, and anything but a regular file or a symlink (a device node or a FIFO
  // would be replaced by a regular file).
  if (is_directory(path_)) fail(EISDIR);
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
    throw Error(ErrorCode::IoError, "cannot write " + path_ + ": not a regular file (a device, FIFO or socket is never replaced)");
  const std::string dir = directory_of(path_);
  // 0666 minus the umask: the committed file gets the usual permissions.
  static const bool named_only = std::getenv("EDGEGROUPS_NO_TMPFILE") != nullptr;
  if (!named_only) {
    fd_ = ::open(dir.c_str(), O_WRONLY | O_TMPFILE | O_CLOEXEC, 0666);
    if (fd_ >= 0) {
      anonymous_ = true;
      return;
    }
    // Kernels or file systems without O_TMPFILE say so with EOPNOTSUPP, EISDIR or
    // EINVAL; anything else (no directory, no permission, read-only) is the real answer.
    if (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL) fail(errno);
  }
  for (int attempt = 0; attempt < 100; ++attempt) {
    temp_path_ = temp_name(path_);
    registry_slot_ = list_temporary(temp_path_);  // before it exists: a signal may come at once
    fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ >= 0) return;
    const int err = errno;
    unlist_temporary(registry_slot_);
    if (err != EEXIST) {
      temp_path_.clear();
      fail(err);
    }
  }
  temp_path_.clear();
  fail(EEXIST);
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::write(const void* data, std::size_t size) {
  if (fd_ < 0) throw Error(ErrorCode::Internal, "write to " + path_ + " after commit");
  if (const int err = write_all(fd_, data, size)) fail(err);
}

void AtomicFile::write_at(std::uint64_t offset, std::string_view bytes) {
  if (fd_ < 0) throw Error(ErrorCode::Internal, "write to " + path_ + " after commit");
  if (const int err = pwrite_all(fd_, bytes.data(), bytes.size(), offset)) fail(err);
}

void AtomicFile::append(const ScratchFile& scratch) {
  if (fd_ < 0) throw Error(ErrorCode::Internal, "write to " + path_ + " after commit");
  // In-kernel copy first (no round trip through user memory; a reflink on some file
  // systems), then read/write where copy_file_range is not supported.
  loff_t from = 0;
  const auto total = static_cast<loff_t>(scratch.size());
  while (from < total) {
    const ssize_t n = ::copy_file_range(scratch.fd_, &from, fd_, nullptr, static_cast<std::size_t>(total - from), 0);
    if (n > 0) continue;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EXDEV && errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP) fail(errno);
    break;
  }
  constexpr std::size_t kChunk = std::size_t{1} << 20;
  std::unique_ptr<char[]> buffer;
  while (from < total) {
    if (!buffer) buffer.reset(new char[kChunk]);
    const ssize_t n = ::pread(scratch.fd_, buffer.get(), std::min<std::size_t>(kChunk, static_cast<std::size_t>(total - from)), from);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) scratch.fail(n < 0 ? errno : EIO);
    write(buffer.get(), static_cast<std::size_t>(n));
    from += n;
  }
}

void AtomicFile::commit() {
  if (fd_ < 0) throw Error(ErrorCode::Internal, "commit of " + path_ + " twice");
  // Write errors on network and delayed-allocation file systems surface only here.
  if (::fsync(fd_) != 0 && errno != EINVAL) fail(errno);  // EINVAL: fsync unsupported (pipes, /dev)
  if (anonymous_) {
    // Named for an instant, so that rename can replace the target atomically (linkat
    // cannot replace anything).
    int err = EEXIST;
    for (int attempt = 0; attempt < 100 && err == EEXIST; ++attempt) {
      temp_path_ = temp_name(path_);
      registry_slot_ = list_temporary(temp_path_);
      err = link_anonymous(fd_, temp_path_);
      if (err != 0) unlist_temporary(registry_slot_);
    }
    if (err != 0) {
      temp_path_.clear();
      fail(err);
    }
  }
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) fail(errno);
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) fail(errno);
  unlist_temporary(registry_slot_);
  committed_ = true;
}

void AtomicFile::fail(int err) const {
  throw Error(ErrorCode::IoError, "cannot write " + path_ + ": " + describe(err, directory_of(path_)));
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) ::close(std::exchange(fd_, -1));
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
  unlist_temporary(registry_slot_);
}

ScratchFile::ScratchFile(std::string path) : path_(std::move(path)) {
  const std::string dir = directory_of(path_);
  fd_ = ::open(dir.c_str(), O_RDWR | O_TMPFILE | O_CLOEXEC, 0600);
  if (fd_ >= 0) return;
  // File systems without O_TMPFILE: a fresh name, unlinked at once.
  const std::string base = path_.substr(path_.find_last_of('/') + 1);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const std::string name = (dir == "/" ? "" : dir) + "/." + base + ".scratch-" + std::to_string(::getpid()) + "-" +
                             std::to_string(temp_counter.fetch_add(1));
    fd_ = ::open(name.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd_ >= 0) {
      ::unlink(name.c_str());
      return;
    }
    if (errno != EEXIST) break;
  }
  fail(errno);
}

ScratchFile::~ScratchFile() {
  if (fd_ >= 0) ::close(fd_);
}

void ScratchFile::write(const void* data, std::size_t size) {
  if (const int err = write_all(fd_, data, size)) fail(err);
  size_ += size;
}

void ScratchFile::fail(int err) const {
  throw Error(ErrorCode::IoError, "cannot write " + path_ + ": " + describe(err, directory_of(path_)));
}

}  // namespace eg::io
