#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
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

// Distinguishes temporaries of concurrent writers in one process (the pid separates
// processes; O_EXCL catches anything else).
std::atomic<unsigned> temp_counter{0};

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw Error(ErrorCode::InvalidArgument, "cannot write a file with an empty name");
  // Refuse early rather than after writing everything and failing the rename.
  if (is_directory(path_)) fail(EISDIR);
  const std::string dir = directory_of(path_);
  const std::string base = path_.substr(path_.find_last_of('/') + 1);
  for (int attempt = 0; attempt < 100; ++attempt) {
    temp_path_ = (dir == "/" ? "" : dir) + "/." + base + ".tmp-" + std::to_string(::getpid()) + "-" +
                 std::to_string(temp_counter.fetch_add(1));
    // 0666 minus the umask: the committed file gets the usual permissions.
    fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ >= 0) return;
    if (errno != EEXIST) break;
  }
  const int err = errno;
  temp_path_.clear();
  fail(err);
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::write(const void* data, std::size_t size) {
  if (fd_ < 0) throw Error(ErrorCode::Internal, "write to " + path_ + " after commit");
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(errno);
    }
    if (n == 0) fail(ENOSPC);  // no progress: the device took nothing
    p += n;
    size -= static_cast<std::size_t>(n);
  }
}

void AtomicFile::commit() {
  if (fd_ < 0) throw Error(ErrorCode::Internal, "commit of " + path_ + " twice");
  // Write errors on network and delayed-allocation file systems surface only here.
  if (::fsync(fd_) != 0 && errno != EINVAL) fail(errno);  // EINVAL: fsync unsupported (pipes, /dev)
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) fail(errno);
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) fail(errno);
  committed_ = true;
}

void AtomicFile::fail(int err) const {
  throw Error(ErrorCode::IoError, "cannot write " + path_ + ": " + describe(err, directory_of(path_)));
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) ::close(std::exchange(fd_, -1));
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
}

}  // namespace eg::io
