// The files a subcommand names on its command line (its input, -o, --stats): two of them
// that are the same file, one of them written, are refused before any work, since the
// write would replace the other (the report replacing the mesh, the mesh the input).
#pragma once

#include <initializer_list>
#include <string>

namespace eg::cli {

struct NamedFile {
  const char* flag;  // how the command line names it: "input", "-o", "--stats"
  std::string path;  // empty: not given
  bool written;
};

// Throws Error(InvalidArgument) "--stats and -o name the same file (PATH)" when two
// given files are the same: the same name, the same name once the directory is resolved
// (./a.ply, d/../a.ply, a symlinked directory), or for existing files the same inode
// (hard links, a symlink to the other file).
void check_distinct_files(std::initializer_list<NamedFile> files);

}  // namespace eg::cli
