#include "io/vdb_archive_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <openvdb/io/Archive.h>
#include <openvdb/io/io.h>

#include <cerrno>
#include <istream>

#include "io/pread_streambuf.h"
#include "io/volume_error.h"

namespace eg::io::vdb {

// Archive's stream set-up and grid reading are protected: this subclass opens a stream
// the way io::File::open does (header, stream metadata, file metadata) and reads grids
// the way io::File::readGrid does, from its own stream.
class ArchiveReader::Stream final : public openvdb::io::Archive {
 public:
  Stream(int fd, std::int64_t size, const std::string& path, std::int64_t descriptors_pos)
      : path_(path), buffer_(fd, size, path), in_(&buffer_) {
    in_.exceptions(std::ios::badbit);  // rethrows a read error from the buffer
    (void)readHeader(in_);  // returns whether the file is new to this archive: always, here
    metadata_ = std::make_shared<openvdb::io::StreamMetadata>();
    metadata_->setSeekable(true);
    openvdb::io::setStreamMetadataPtr(in_, metadata_, /*transfer=*/false);
    setFormatVersion(in_);
    setLibraryVersion(in_);
    setDataCompression(in_);
    // File-level metadata: not used, and checked (check_file). Skipped, not read: it
    // holds the edgegroups index, a megabyte for 32768 grids, and every stream opens so.
    in_.seekg(descriptors_pos);
  }

  // The grid descriptors: OpenVDB's reading of them, or for an indexed file
  // (FileLayout::indexed) the grids the layout check took from the index.
  std::vector<openvdb::io::GridDescriptor> read_descriptors(const FileLayout& layout) {
    if (layout.indexed) {
      std::vector<openvdb::io::GridDescriptor> grids;
      grids.reserve(layout.grids.size());
      for (const GridEntry& e : layout.grids) {
        grids.emplace_back(e.unique_name, e.type, e.half);
        grids.back().setGridPos(e.grid_pos);
        grids.back().setBlockPos(e.block_pos);
        grids.back().setEndPos(e.end_pos);
      }
      return grids;
    }
    if (!inputHasGridOffsets())
      OPENVDB_THROW(openvdb::IoError, "the file was written as a stream, without grid offsets");
    const std::int32_t count = readGridCount(in_);
    if (count < 0) OPENVDB_THROW(openvdb::IoError, "negative grid count");
    std::vector<openvdb::io::GridDescriptor> grids(static_cast<std::size_t>(count));
    for (auto& gd : grids) {
      gd.read(in_);
      gd.seekToEnd(in_);
    }
    return grids;
  }

  // Grid `gd`'s metadata and transform (an empty tree) after check_grid on its bytes, and
  // f(grid, bytes from its topology on, compression flags) while they are held.
  void with_tree_bytes(const openvdb::io::GridDescriptor& gd, const GridEntry& entry, const std::optional<IndexBox>& within,
                       const TreeBytesFunction& f) {
    const std::string_view bytes = window(entry, gd.getEndPos());
    check_grid(path_, entry, bytes, within);
    in_.clear();
    gd.seekToGrid(in_);
    openvdb::GridBase::Ptr grid = openvdb::GridBase::createGrid(gd.gridType());
    grid->setSaveFloatAsHalf(gd.saveFloatAsHalf());
    readGridCompression(in_);
    grid->readMeta(in_);
    grid->readTransform(in_);
    const std::int64_t topology = std::int64_t(in_.tellg()) - gd.getGridPos();
    if (topology < 0 || topology > std::int64_t(bytes.size()))
      throw Error(ErrorCode::Internal, path_ + ": a grid's topology outside its bytes");
    f(*grid, bytes.substr(std::size_t(topology)), openvdb::io::getDataCompression(in_));
  }

  // Grid `gd` (whole, or its metadata and transform), after checking its bytes as
  // `entry` describes them.
  openvdb::GridBase::Ptr read(const openvdb::io::GridDescriptor& gd, const GridEntry& entry, bool whole,
                              const std::optional<IndexBox>& within) {
    const std::string_view bytes = window(entry, whole ? gd.getEndPos() : gd.getBlockPos());
    if (whole)
      check_grid(path_, entry, bytes, within);
    else
      check_grid_header(path_, entry, bytes);
    in_.clear();
    gd.seekToGrid(in_);
    openvdb::GridBase::Ptr grid = openvdb::GridBase::createGrid(gd.gridType());
    grid->setSaveFloatAsHalf(gd.saveFloatAsHalf());
    if (whole) {
      Archive::readGrid(grid, gd, in_);
    } else {
      readGridCompression(in_);
      grid->readMeta(in_);
      grid->readTransform(in_);
    }
    return grid;
  }

 private:
  // Reads grid `entry`'s descriptor and its bytes up to `end` with one read, checks the
  // descriptor (it was taken from the index: check_descriptor) and returns the bytes from
  // the grid's start on.
  std::string_view window(const GridEntry& entry, std::int64_t end) {
    buffer_.window(entry.header_pos, end);
    check_descriptor(path_, entry, buffer_.bytes());
    return buffer_.bytes().substr(std::size_t(entry.grid_pos - entry.header_pos));
  }

  std::string path_;
  PreadStreambuf buffer_;
  std::istream in_;
  openvdb::io::StreamMetadata::Ptr metadata_;
};

// A stream taken from the idle list for one read, given back after it.
struct ArchiveReader::Borrowed {
  const ArchiveReader* owner;
  std::unique_ptr<Stream> stream;
  ~Borrowed() {
    if (!stream) return;
    std::lock_guard<std::mutex> lock(owner->mutex_);
    owner->idle_.push_back(std::move(stream));
  }
};

ArchiveReader::ArchiveReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int err = errno;
    ::close(fd_);
    fail(ErrorCode::IoError, path, "cannot read: " + errno_text(err));
  }
  size_ = std::int64_t(st.st_size);
  // Every read is a piece of the file: the grid descriptors (one before each grid, when the
  // file has no index), then whole grids, a tile each, skipping the inactive ones. The
  // kernel's own read-ahead (8 MiB windows on this VM's disk) also read what lies between:
  // measured on 1024^3 with a cold page cache, 848-892 MB read from the disk without this
  // hint, 639-696 MB with it, for 348 MB of active tiles (bench/results/out_of_core.md,
  // "Cold cache"); before the descriptor walk too, since the walk alone read the whole
  // 5.3 GB of a 2048^3 file ("Index"). A hint: its failure changes nothing but speed.
  (void)::posix_fadvise(fd_, 0, 0, POSIX_FADV_RANDOM);
  try {
    layout_ = check_file(path_, FileByteReader(fd_, size_, path_));
    Borrowed b = borrow();
    grids_ = b.stream->read_descriptors(layout_);
    if (grids_.size() != layout_.grids.size())
      throw Error(ErrorCode::Internal, path_ + ": OpenVDB and the layout check read different grid counts");
  } catch (...) {
    idle_.clear();
    ::close(fd_);
    throw;
  }
}

ArchiveReader::~ArchiveReader() {
  idle_.clear();
  if (fd_ >= 0) ::close(fd_);
}

ArchiveReader::Borrowed ArchiveReader::borrow() const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!idle_.empty()) {
      std::unique_ptr<Stream> stream = std::move(idle_.back());
      idle_.pop_back();
      return Borrowed{this, std::move(stream)};
    }
  }
  return Borrowed{this, std::make_unique<Stream>(fd_, size_, path_, layout_.descriptors_pos)};
}

openvdb::GridBase::Ptr ArchiveReader::read_metadata(std::size_t i) const {
  Borrowed b = borrow();
  return b.stream->read(grids_.at(i), layout_.grids.at(i), /*whole=*/false, std::nullopt);
}

openvdb::GridBase::Ptr ArchiveReader::read_grid(std::size_t i, const std::optional<IndexBox>& within) const {
  Borrowed b = borrow();
  return b.stream->read(grids_.at(i), layout_.grids.at(i), /*whole=*/true, within);
}

void ArchiveReader::with_tree_bytes(std::size_t i, const std::optional<IndexBox>& within,
                                    const TreeBytesFunction& f) const {
  Borrowed b = borrow();
  b.stream->with_tree_bytes(grids_.at(i), layout_.grids.at(i), within, f);
}

void ArchiveReader::check_for_delayed_loading(std::size_t i) const {
  const GridEntry& entry = layout_.grids.at(i);
  const FileByteReader file(fd_, size_, path_);
  std::string descriptor(std::size_t(entry.grid_pos - entry.header_pos), '\0');
  descriptor.resize(file.read(entry.header_pos, descriptor.data(), descriptor.size()));
  check_descriptor(path_, entry, descriptor);
  check_grid_for_delayed_loading(path_, entry, file);
}

}  // namespace eg::io::vdb
