// Reads the grids of a .vdb file through our own streams (io/pread_streambuf.h) instead
// of io::File's std::ifstream: every thread reads with its own stream over one file
// descriptor, a grid's bytes come in with one pread, and OpenVDB's many position queries
// cost nothing. A grid is read whole (no delayed loading), so it owns its leaves and the
// memory it takes is known. Includes OpenVDB: only for io/vdb_*.cpp.
#pragma once

#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/vdb_validate.h"

namespace eg::io::vdb {

class ArchiveReader {
 public:
  // Opens `path`, checks its layout (io/vdb_validate.h: OpenVDB trusts the lengths and
  // offsets it reads) and reads its header and grid descriptors. Throws
  // Error(InvalidInput, Unsupported) for what the check refuses, Error(IoError) if the
  // file cannot be read, openvdb exceptions for what OpenVDB refuses.
  explicit ArchiveReader(const std::string& path);
  ~ArchiveReader();
  ArchiveReader(const ArchiveReader&) = delete;
  ArchiveReader& operator=(const ArchiveReader&) = delete;

  // The grids in file order, as OpenVDB and as the layout check read them.
  const std::vector<openvdb::io::GridDescriptor>& grids() const { return grids_; }
  const std::vector<GridEntry>& entries() const { return layout_.grids; }
  const std::string& path() const { return path_; }

  // Grid i's metadata and transform, with an empty tree (both checked first).
  openvdb::GridBase::Ptr read_metadata(std::size_t i) const;
  // Grid i, whole, after check_grid on its bytes (a scalar grid; with `within`, every
  // node inside it). Safe to call from several threads at once. (OpenVDB can also read
  // a grid clipped to a box, decompressing only the leaves inside, but its clip visits
  // every one of the 32^3 slots of the top internal node: slower than reading a
  // 64^3 tile whole.)
  openvdb::GridBase::Ptr read_grid(std::size_t i, const std::optional<IndexBox>& within = std::nullopt) const;
  // Grid i's bytes after check_grid on them (as read_grid), handed to f with the grid's
  // metadata and transform (an empty tree), its bytes from the topology on and its
  // compression flags, for a caller that decodes the tree itself (io/vdb_tree_decode.h).
  using TreeBytesFunction = std::function<void(const openvdb::GridBase&, std::string_view, std::uint32_t)>;
  void with_tree_bytes(std::size_t i, const std::optional<IndexBox>& within, const TreeBytesFunction& f) const;
  // Checks grid i for OpenVDB's delayed loading (check_grid_for_delayed_loading),
  // reading the file in pieces.
  void check_for_delayed_loading(std::size_t i) const;

 private:
  class Stream;  // an io::Archive over its own PreadStreambuf
  struct Borrowed;
  Borrowed borrow() const;

  std::string path_;
  int fd_ = -1;
  std::int64_t size_ = 0;
  FileLayout layout_;
  std::vector<openvdb::io::GridDescriptor> grids_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Stream>> idle_;  // streams not in use
};

}  // namespace eg::io::vdb
