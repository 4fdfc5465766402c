#include "tools/cli_paths.h"

#include <sys/stat.h>

#include <climits>
#include <cstdlib>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg::cli {

namespace {

// The path with its directory resolved (the file itself need not exist); the path as
// given when the directory cannot be resolved.
std::string resolved(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  const std::string base = path.substr(slash == std::string::npos ? 0 : slash + 1);
  char buffer[PATH_MAX];
  if (!::realpath(dir.c_str(), buffer)) return path;
  const std::string d = buffer;
  return (d == "/" ? "" : d) + "/" + base;
}

bool same_file(const std::string& a, const std::string& b) {
  if (a == b || resolved(a) == resolved(b)) return true;
  struct stat sa {}, sb {};
  return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

}  // namespace

void check_distinct_files(std::initializer_list<NamedFile> files) {
  const std::vector<NamedFile> given(files);
  for (std::size_t i = 0; i < given.size(); ++i)
    for (std::size_t j = i + 1; j < given.size(); ++j) {
      const NamedFile& a = given[i];
      const NamedFile& b = given[j];
      if (a.path.empty() || b.path.empty() || !(a.written || b.written)) continue;
      if (same_file(a.path, b.path))
        throw Error(ErrorCode::InvalidArgument, std::string(a.flag) + " and " + b.flag + " name the same file (" +
                                                    b.path + "): writing one would replace the other");
    }
}

}  // namespace eg::cli
