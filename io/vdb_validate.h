// A structural check of .vdb files before OpenVDB reads them. OpenVDB trusts every size
// and count it reads: a corrupt chunk length overflows a heap buffer, a string length
// allocates gigabytes, a misaligned metadata value makes every later field garbage. So
// each part OpenVDB is about to read is walked here first, field by field, the way
// OpenVDB 10 reads it (io::Archive, MetaMap, math::Transform, tree::RootNode,
// InternalNode and LeafNode, io::readCompressedValues), with every length checked
// against the byte range it must fit in:
// - the file: header, file metadata, grid descriptors (each grid's bytes inside the file,
//   grids in order, unique names); for a file with an edgegroups index (io/vdb_index.h),
//   the first descriptor and the index, and each grid's descriptor when it is read;
// - a grid's header: its compression flags, metadata (fixed-size types must have their
//   size, booleans 0 or 1) and transform (a known map type);
// - a scalar grid's tree (float, double, int32, int64; half floats included): node masks,
//   tile and child counts against the bytes left, child origins aligned, distinct and in
//   the order OpenVDB reads their buffers back, child and value masks disjoint, every
//   compressed chunk framed as its reader expects (an uncompressed chunk exactly the
//   node's value count, a Blosc chunk whose header gives the same sizes, zlib chunks
//   bounded by the grid's bytes), the buffers' masks equal to the topology's, the
//   topology ending exactly at the grid's block position and the buffers at its end;
//   optionally every node inside a declared box.
// Format versions 222 to 224 (OpenVDB 3 and later) are supported; older and newer ones
// are refused. Nothing here includes OpenVDB: the checks read bytes only.
//
// Errors: Error(InvalidInput) "PATH: corrupt OpenVDB file: grid 'NAME': problem (at byte
// N)", Error(Unsupported) for valid files we do not read, Error(IoError) for read errors.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace eg::io::vdb {

// What the file header and a grid descriptor say.
struct GridEntry {
  std::string unique_name;  // as stored (may carry OpenVDB's "\x1e" suffix)
  std::string type;         // e.g. "Tree_float_5_4_3", without "_HalfFloat"
  bool half = false;        // values stored as 16-bit floats
  std::string instance_parent;  // non-empty for an instanced grid (shares a tree)
  std::int64_t header_pos = 0;  // where its descriptor starts (it ends at grid_pos)
  std::int64_t grid_pos = 0, block_pos = 0, end_pos = 0;
};

struct FileLayout {
  std::uint32_t version = 0;
  std::vector<GridEntry> grids;
  std::int64_t descriptors_pos = 0;  // the grid count's position: the file metadata ends there
  bool indexed = false;  // the grids past the first came from the edgegroups index (io/vdb_index.h)
};

// An inclusive index box.
struct IndexBox {
  std::array<std::int64_t, 3> lo{0, 0, 0}, hi{0, 0, 0};
};

// The grid's name as users know it: OpenVDB's unique-name suffix ("\x1e" + N) dropped.
std::string grid_name(const GridEntry& grid);

// Reads `n` bytes at file offset `at` into dst; returns how many it read (fewer only at
// the end of the file). Throws on read errors.
class ByteReader {
 public:
  virtual ~ByteReader() = default;
  virtual std::size_t read(std::int64_t at, char* dst, std::size_t n) const = 0;
  virtual std::int64_t size() const = 0;
};

// A ByteReader over an open file descriptor (pread; the descriptor stays the caller's).
class FileByteReader final : public ByteReader {
 public:
  FileByteReader(int fd, std::int64_t size, std::string path) : fd_(fd), size_(size), path_(std::move(path)) {}
  std::size_t read(std::int64_t at, char* dst, std::size_t n) const override;
  std::int64_t size() const override { return size_; }

 private:
  int fd_;
  std::int64_t size_;
  std::string path_;
};

// Header, file metadata and grid descriptors of the file `reader` reads. With an
// edgegroups index in its metadata (io/vdb_index.h) only the first descriptor is read,
// the other grids come from the index, checked against the file.
FileLayout check_file(const std::string& path, const ByteReader& reader);

// Grid `grid`'s descriptor as OpenVDB writes it (GridDescriptor::writeHeader and
// writeStreamPos): grid_pos - header_pos bytes when `grid` was read from the file.
std::string descriptor_bytes(const GridEntry& grid);
// That `bytes`, the file's bytes from grid.header_pos on (at least to grid_pos), are
// `grid`'s descriptor: for a grid taken from an index, the grid's own descriptor agrees
// with it. Throws Error(InvalidInput) otherwise.
void check_descriptor(const std::string& path, const GridEntry& grid, std::string_view bytes);

// Grid `grid`'s compression flags, metadata and transform: `bytes` are the file's bytes
// from grid.grid_pos on (at least up to its block position).
void check_grid_header(const std::string& path, const GridEntry& grid, std::string_view bytes);

// True for the grid types check_grid_tree knows (scalar float, double, int32, int64).
bool is_scalar_grid_type(std::string_view type);

// Grid `grid`'s header, topology and buffers, for a grid read whole (Archive::readGrid):
// `bytes` are its bytes [grid_pos, end_pos); with `within`, every tile and node must
// overlap that box.
void check_grid(const std::string& path, const GridEntry& grid, std::string_view bytes,
                const std::optional<IndexBox>& within = std::nullopt);
// The same for a grid OpenVDB will load leaf by leaf later (delayed loading), reading its
// bytes from the file in pieces: every compressed leaf chunk is also decompressed (and
// dropped), because a leaf that fails to load later corrupts OpenVDB's tree.
void check_grid_for_delayed_loading(const std::string& path, const GridEntry& grid, const ByteReader& reader);

}  // namespace eg::io::vdb
