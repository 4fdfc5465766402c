// open_vdb_source: checks a .vdb file's layout against its size, reads its grid
// descriptors, and opens the tiled source (a file from `edgegroups brick`) or the plain
// one (any other tool's file).
#include <sys/stat.h>

#include <cerrno>
#include <fstream>

#include "io/vdb_sources.h"
#include "io/vdb_volume.h"
#include "io/volume_error.h"

namespace eg::io {

namespace {

// OpenVDB trusts the offsets and string lengths in a file: a truncated file can make it
// allocate and copy gigabytes or read past the end. So the file's layout (header,
// file metadata, grid descriptors and their byte ranges) is checked against its size
// first; this walks the same fields io::File::open reads (Archive::readHeader,
// MetaMap::readMeta, GridDescriptor::read).
class LayoutCheck {
 public:
  explicit LayoutCheck(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
    in_.seekg(0, std::ios::end);
    size_ = std::int64_t(in_.tellg());
    in_.seekg(0);
  }

  void run() {
    if (size_ < 8 || number<std::int64_t>() != openvdb::OPENVDB_MAGIC)
      fail(ErrorCode::InvalidInput, path_, "not an OpenVDB file (bad magic number)");
    const auto version = number<std::uint32_t>();
    if (version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) return;  // old layouts: OpenVDB's checks only
    skip(8);                                     // library version
    const bool has_offsets = number<char>() != 0;
    skip(36);                                    // UUID as text
    for (auto n = number<std::uint32_t>(); n > 0; --n) {  // file metadata: name, type, value
      skip_string();
      skip_string();
      skip_string();
    }
    if (!has_offsets) return;  // written as a stream: nothing to check against
    const auto grids = number<std::int32_t>();
    if (grids < 0) corrupt();
    for (std::int32_t g = 0; g < grids; ++g) {
      skip_string();  // unique name
      skip_string();  // grid type
      skip_string();  // instance parent
      const auto grid_pos = number<std::int64_t>(), block_pos = number<std::int64_t>(), end_pos = number<std::int64_t>();
      if (grid_pos != pos() || block_pos < grid_pos || end_pos < block_pos) corrupt();
      if (end_pos > size_) fail(ErrorCode::InvalidInput, path_, "truncated OpenVDB file: a grid ends past the end of the file");
      in_.seekg(end_pos);
    }
  }

 private:
  template <class N>
  N number() {
    N n{};
    if (pos() + std::int64_t(sizeof n) > size_) truncated();
    in_.read(reinterpret_cast<char*>(&n), sizeof n);
    return n;
  }
  void skip(std::int64_t n) {
    if (n < 0 || pos() + n > size_) truncated();
    in_.seekg(pos() + n);
  }
  void skip_string() { skip(std::int64_t(number<std::uint32_t>())); }
  std::int64_t pos() { return std::int64_t(in_.tellg()); }
  [[noreturn]] void truncated() const { fail(ErrorCode::InvalidInput, path_, "truncated OpenVDB file: its header ends early"); }
  [[noreturn]] void corrupt() const { fail(ErrorCode::InvalidInput, path_, "corrupt OpenVDB file: bad grid offsets"); }

  std::string path_;
  std::ifstream in_;
  std::int64_t size_ = 0;
};

}  // namespace

std::unique_ptr<VolumeSource> open_vdb_source(const std::string& path, const ReadOptions& options) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
  if (S_ISDIR(st.st_mode)) fail(ErrorCode::IoError, path, "cannot read: is a directory");
  LayoutCheck(path).run();
  openvdb::initialize();
  try {
    auto reader = std::make_shared<const vdb::ArchiveReader>(path);
    if (reader->grids().empty()) fail(ErrorCode::InvalidInput, path, "the OpenVDB file holds no grid");
    const openvdb::GridBase::Ptr first = reader->read_metadata(0);
    if (first->getMetadata<openvdb::Int32Metadata>(vdb::kFormatKey))
      return vdb::open_tiled_source(path, options, std::move(reader), *first);
    return vdb::open_plain_source(path, options, *reader);
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {  // openvdb::Exception and what the standard library throws
    fail(ErrorCode::InvalidInput, path, "not a valid OpenVDB file: " + vdb::one_line(e.what()));
  }
}

}  // namespace eg::io
