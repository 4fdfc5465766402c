// convert_to_vdb: a volume file, read a layer of tiles at a time, written as one .vdb
// holding one grid per tile (io/vdb_volume.h explains the layout and why).
#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>
#include <tbb/info.h>
#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <streambuf>
#include <vector>

#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "engine/voxel_dispatch.h"
#include "io/atomic_file.h"
#include "io/vdb_apron.h"
#include "io/vdb_grid.h"
#include "io/vdb_index.h"
#include "io/vdb_volume.h"
#include "io/volume_header.h"  // ends_with_nocase
#include "io/volume_slabs.h"

namespace eg::io {

namespace {

using openvdb::Coord;

// A seekable std::streambuf over an AtomicFile: OpenVDB writes through an ostream and
// seeks back to patch each grid's offsets, AtomicFile gives the temporary file, the
// error messages and the final rename.
class AtomicFileBuf : public std::streambuf {
 public:
  explicit AtomicFileBuf(AtomicFile& file) : file_(file), buffer_(std::size_t(1) << 20) { reset(); }
  std::uint64_t size() const { return end_; }

 protected:
  int_type overflow(int_type c) override {
    flush();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override {
    flush();
    return 0;
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::out)) return pos_type(off_type(-1));
    flush();
    const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? off_type(pos_) : off_type(end_);
    return seekpos(pos_type(base + off), which);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    if (!(which & std::ios_base::out) || off_type(pos) < 0) return pos_type(off_type(-1));
    flush();
    pos_ = std::uint64_t(off_type(pos));
    return pos;
  }

 private:
  void reset() { setp(buffer_.data(), buffer_.data() + buffer_.size()); }
  void flush() {
    const std::size_t n = std::size_t(pptr() - pbase());
    if (n == 0) return;
    file_.write_at(pos_, std::string_view(pbase(), n));
    pos_ += n;
    end_ = std::max(end_, pos_);
    reset();
  }

  AtomicFile& file_;
  std::vector<char> buffer_;
  std::uint64_t pos_ = 0;  // file offset of pbase()
  std::uint64_t end_ = 0;
};

// io::Archive::write takes every grid at once; this writes the same stream (header,
// file metadata, grid count, grids) one grid at a time, so only a few tiles' trees
// exist at once. serialize() is Archive::writeGrid into memory, safe to run for several
// grids in parallel (compression is most of the time); append() then copies the bytes
// in, shifting the grid's three stream offsets by where it lands. With `tiles`, the file
// metadata holds the grid index (io/vdb_index.h): reserved here, filled in by finish().
class GridStreamWriter : public openvdb::io::Archive {
 public:
  GridStreamWriter(std::ostream& os, std::uint32_t compression, std::int32_t grid_count,
                   std::optional<std::array<std::int64_t, 3>> tiles)
      : os_(os), expected_(grid_count), stream_metadata_(new openvdb::io::StreamMetadata) {
    setCompression(compression);
    openvdb::io::setStreamMetadataPtr(os_, stream_metadata_, /*transfer=*/false);
    openvdb::io::setDataCompression(os_, compression);
    openvdb::io::setWriteGridStatsMetadata(os_, isGridStatsMetadataEnabled());
    writeHeader(os_, /*seekable=*/true);
    uuid_at_ = std::int64_t(os_.tellp()) - kUuidChars;  // the header ends with the file's UUID
    openvdb::MetaMap file_metadata;
    if (tiles) {
      index_.emplace();
      index_->tiles = *tiles;
      index_->grids.resize(std::size_t(grid_count));  // all positions 0 until finish()
      file_metadata.insertMeta(vdb::kIndexKey, openvdb::StringMetadata(vdb::encode_index(*index_)));
    }
    file_metadata.writeMeta(os_);
    // The index string is the metadata's only entry, so its value is its last bytes.
    if (index_) index_at_ = std::int64_t(os_.tellp()) - std::int64_t(vdb::index_chars(grid_count));
    os_.write(reinterpret_cast<const char*>(&grid_count), sizeof grid_count);
  }

  // Archive::writeGrid into memory, without its "__delayedload" metadata: that stores
  // every leaf's compressed size, found by compressing the leaf (so every grid was
  // compressed twice, a third of the conversion's time), for OpenVDB's delayed loading,
  // which our reader does not use (io/vdb_tiled_source.cpp reads a tile whole, and
  // vdb::initialize drops that metadata on reading) and which OpenVDB does without, as
  // for files older than it. Every other byte is what writeGrid writes.
  std::string serialize(const openvdb::GridBase::ConstPtr& grid) const {
    std::ostringstream os(std::ios::binary);
    auto metadata = std::make_shared<openvdb::io::StreamMetadata>(*stream_metadata_);
    metadata->setHalfFloat(grid->saveFloatAsHalf());
    metadata->gridMetadata() = static_cast<const openvdb::MetaMap&>(*grid);
    openvdb::io::setStreamMetadataPtr(os, metadata, /*transfer=*/false);
    openvdb::io::setVersion(os, openvdb::io::getLibraryVersion(os_), openvdb::io::getFormatVersion(os_));
    openvdb::io::setDataCompression(os, compression());
    openvdb::io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
    openvdb::io::GridDescriptor descriptor(grid->getName(), grid->type(), grid->saveFloatAsHalf());
    descriptor.writeHeader(os);
    const std::streamoff offsets_at = os.tellp();
    descriptor.writeStreamPos(os);  // patched below, once the offsets are known
    descriptor.setGridPos(os.tellp());
    setGridCompression(os, *grid);
    if (openvdb::io::getWriteGridStatsMetadata(os)) {
      const openvdb::GridBase::Ptr copy = openvdb::ConstPtrCast<openvdb::GridBase>(grid->copyGrid());  // shallow
      copy->addStatsMetadata();
      copy->insertMeta(openvdb::GridBase::META_FILE_COMPRESSION,
                       openvdb::StringMetadata(openvdb::io::compressionToString(compression())));
      copy->writeMeta(os);
    } else {
      grid->writeMeta(os);
    }
    grid->writeTransform(os);
    grid->writeTopology(os);
    descriptor.setBlockPos(os.tellp());
    grid->writeBuffers(os);
    descriptor.setEndPos(os.tellp());
    os.seekp(offsets_at, std::ios_base::beg);
    descriptor.writeStreamPos(os);
    descriptor.seekToEnd(os);
    return std::move(os).str();
  }

  // A hash of one grid's serialized bytes, to derive the file's UUID from its content
  // (finish): computed where the grids are serialized, in parallel.
  static std::uint64_t content_hash(const std::string& bytes) {
    // Four independent lanes of 8-byte words (fast: the hash is no cost next to
    // compression), mixed at the end.
    std::uint64_t lane[4] = {0x9e3779b97f4a7c15ULL ^ bytes.size(), 1, 2, 3};
    constexpr std::uint64_t kPrime = 0x100000001b3ULL;
    std::size_t i = 0;
    for (; i + 32 <= bytes.size(); i += 32)
      for (int k = 0; k < 4; ++k) {
        std::uint64_t w;
        std::memcpy(&w, bytes.data() + i + 8 * k, 8);
        lane[k] = (lane[k] ^ w) * kPrime;
      }
    std::uint64_t h = mix(lane[0]) ^ mix(lane[1] + 1) ^ mix(lane[2] + 2) ^ mix(lane[3] + 3);
    for (; i < bytes.size(); ++i) h = (h ^ std::uint8_t(bytes[i])) * kPrime;
    return mix(h);
  }

  void append(std::string bytes, std::uint64_t hash) {
    hash_ = mix(hash_ ^ hash) + std::uint64_t(written_);
    // The descriptor: three length-prefixed strings (name, type, instance parent), then
    // the grid, block and end offsets, here relative to the start of `bytes`.
    std::size_t at = 0;
    for (int i = 0; i < 3; ++i) {
      std::uint32_t n = 0;
      std::memcpy(&n, bytes.data() + at, sizeof n);
      at += sizeof n + n;
    }
    const std::int64_t base = std::int64_t(os_.tellp());
    std::int64_t positions[3];
    for (int i = 0; i < 3; ++i) {
      std::int64_t& offset = positions[i];
      std::memcpy(&offset, bytes.data() + at + 8 * i, sizeof offset);
      offset += base;
      std::memcpy(bytes.data() + at + 8 * i, &offset, sizeof offset);
    }
    if (index_) index_->grids.at(std::size_t(written_)) = {positions[0], positions[1], positions[2]};
    os_.write(bytes.data(), std::streamsize(bytes.size()));
    ++written_;
  }

  // The UUID OpenVDB's header gives the file is random; ours is a hash of the grids, so
  // that the same input and options give the same bytes, whatever the threads.
  void finish() {
    if (written_ != expected_)
      throw Error(ErrorCode::Internal, "wrote " + std::to_string(written_) + " of " + std::to_string(expected_) + " grids");
    char uuid[kUuidChars + 1];
    const std::uint64_t a = mix(hash_), b = mix(hash_ ^ 0x2545f4914f6cdd1dULL);
    // 8-4-4-4-12 hex digits, version 8 (custom) and the RFC 4122 variant.
    std::snprintf(uuid, sizeof uuid, "%08x-%04x-8%03x-%04x-%012llx", unsigned(a >> 32), unsigned(a >> 16 & 0xffff),
                  unsigned(a & 0xfff), unsigned(0x8000 | (b >> 48 & 0x3fff)),
                  static_cast<unsigned long long>(b & 0xffffffffffffULL));
    const std::streampos end = os_.tellp();
    os_.seekp(uuid_at_);
    os_.write(uuid, kUuidChars);
    if (index_) {
      const std::string text = vdb::encode_index(*index_);
      os_.seekp(index_at_);
      os_.write(text.data(), std::streamsize(text.size()));
    }
    os_.seekp(end);
    os_.flush();
  }

 private:
  std::ostream& os_;
  std::int32_t expected_;
  std::int32_t written_ = 0;
  static constexpr int kUuidChars = 36;
  std::int64_t uuid_at_ = 0;
  std::uint64_t hash_ = 0;
  std::optional<vdb::GridIndex> index_;
  std::int64_t index_at_ = 0;  // where the index string's characters start
  static std::uint64_t mix(std::uint64_t x) {  // splitmix64's finalizer
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  openvdb::io::StreamMetadata::Ptr stream_metadata_;
};

std::uint32_t compression_flags(VdbCompression c) {
  using namespace openvdb::io;
  switch (c) {
    case VdbCompression::Blosc:
      if (!Archive::hasBloscCompression())
        throw Error(ErrorCode::Unsupported, "this OpenVDB library was built without Blosc: use --compression zip");
      return COMPRESS_BLOSC | COMPRESS_ACTIVE_MASK;
    case VdbCompression::Zip: return COMPRESS_ZIP | COMPRESS_ACTIVE_MASK;
    case VdbCompression::None: return COMPRESS_NONE;
  }
  return COMPRESS_NONE;
}

template <class V>
bool same_bits(const V& a, const V& b) {
  return std::memcmp(&a, &b, sizeof(V)) == 0;
}

// A box of samples [lo, hi) in global indices.
struct Box {
  Dims lo{0, 0, 0}, hi{0, 0, 0};
};

struct TileCounts {
  std::int64_t leaves = 0, tiles = 0, apron_bytes = 0;
};

vdb::IndexBox inclusive(const Box& b) {
  vdb::IndexBox box;
  for (int a = 0; a < 3; ++a) box.lo[a] = b.lo[a], box.hi[a] = b.hi[a] - 1;
  return box;
}

// The apron string (io/vdb_apron.h) of a tile holding `held` whose tree holds `own`, from
// `slices` (as build_tile reads them).
std::string apron_string(const unsigned char* slices, const Dims& dims, std::int64_t first_slice, const Box& held,
                         const Box& own, std::size_t voxel_size, VdbCompression compression) {
  const vdb::IndexBox h = inclusive(held), o = inclusive(own);
  std::string bytes(std::size_t(vdb::apron_samples(h, o)) * voxel_size, '\0');
  char* at = bytes.data();
  vdb::for_each_apron_run(h, o, [&](std::int64_t z, std::int64_t y, std::int64_t x0, std::int64_t count) {
    const std::size_t n = std::size_t(count) * voxel_size;
    std::memcpy(at, slices + std::size_t(((z - first_slice) * dims[1] + y) * dims[0] + x0) * voxel_size, n);
    at += n;
  });
  return vdb::encode_apron(bytes, compression, voxel_size);
}

// The tree of one tile: the samples in `samples` (a box of sample indices) of `slices` (a
// slab of whole slices starting at z = first_slice), at grid index = sample index + `offset`
// (vdb::TileLayout). Leaves where a block varies, 8^3 tiles where it is uniform, one tile
// per 128^3 node region of a single value.
template <class T, class GridT>
typename GridT::Ptr build_tile(const T* slices, const Dims& dims, std::int64_t first_slice, const Box& samples, int offset,
                               TileCounts& counts) {
  using ValueT = typename GridT::ValueType;
  using LeafT = typename GridT::TreeType::LeafNodeType;
  constexpr std::int64_t kRegion = 128;
  const std::int64_t X = dims[0], Y = dims[1];
  const Box box{{samples.lo[0] + offset, samples.lo[1] + offset, samples.lo[2] + offset},
                {samples.hi[0] + offset, samples.hi[1] + offset, samples.hi[2] + offset}};  // grid indices
  typename GridT::Ptr grid = GridT::create(ValueT(0));
  auto& tree = grid->tree();
  std::vector<std::pair<Coord, ValueT>> tiles;
  ValueT block[512];
  for (std::int64_t rz = box.lo[2] / kRegion * kRegion; rz < box.hi[2]; rz += kRegion)
    for (std::int64_t ry = box.lo[1] / kRegion * kRegion; ry < box.hi[1]; ry += kRegion)
      for (std::int64_t rx = box.lo[0] / kRegion * kRegion; rx < box.hi[0]; rx += kRegion) {
        const Dims lo{std::max(rx, box.lo[0]), std::max(ry, box.lo[1]), std::max(rz, box.lo[2])};
        const Dims hi{std::min(rx + kRegion, box.hi[0]), std::min(ry + kRegion, box.hi[1]), std::min(rz + kRegion, box.hi[2])};
        const bool region_full = lo == Dims{rx, ry, rz} && hi == Dims{rx + kRegion, ry + kRegion, rz + kRegion};
        bool all_tiles_equal = region_full;
        tiles.clear();
        // Blocks on the 8^3 leaf lattice (a box of format 3 started one index past it).
        for (std::int64_t bz = lo[2] & ~std::int64_t(7); bz < hi[2]; bz += 8)
          for (std::int64_t by = lo[1] & ~std::int64_t(7); by < hi[1]; by += 8)
            for (std::int64_t bx = lo[0] & ~std::int64_t(7); bx < hi[0]; bx += 8) {
              // The block's samples inside the box: [x0, x1) x [y0, y1) x [z0, z1) of it.
              const int x0 = int(std::max(lo[0] - bx, std::int64_t(0))), x1 = int(std::min<std::int64_t>(8, hi[0] - bx));
              const int y0 = int(std::max(lo[1] - by, std::int64_t(0))), y1 = int(std::min<std::int64_t>(8, hi[1] - by));
              const int z0 = int(std::max(lo[2] - bz, std::int64_t(0))), z1 = int(std::min<std::int64_t>(8, hi[2] - bz));
              const bool full = x0 == 0 && y0 == 0 && z0 == 0 && x1 == 8 && y1 == 8 && z1 == 8;
              const auto row = [&](int ly, int lz) {
                return slices + ((bz + lz - offset - first_slice) * Y + (by + ly - offset)) * X + (bx - offset);
              };
              if (full) {
                // The transpose to VDB's z-fastest order with fixed bounds, a column of 8
                // contiguous values at a time (with the general loop below, building the
                // tiles was 17 % of the conversion's profile; with this, 11 %).
                for (int ly = 0; ly < 8; ++ly) {
                  const T* rows[8];
                  for (int lz = 0; lz < 8; ++lz) rows[lz] = row(ly, lz);
                  for (int lx = 0; lx < 8; ++lx)
                    for (int lz = 0; lz < 8; ++lz) block[(lx << 6) | (ly << 3) | lz] = ValueT(rows[lz][lx]);
                }
              } else {
                std::fill(block, block + 512, ValueT(0));
                for (int lz = z0; lz < z1; ++lz)
                  for (int ly = y0; ly < y1; ++ly) {
                    const T* r = row(ly, lz);
                    for (int lx = x0; lx < x1; ++lx) block[(lx << 6) | (ly << 3) | lz] = ValueT(r[lx]);
                  }
              }
              const Coord c{int(bx), int(by), int(bz)};
              bool uniform = full;
              for (int i = 1; uniform && i < 512; ++i) uniform = same_bits(block[i], block[0]);
              if (uniform) {
                if (all_tiles_equal && !tiles.empty() && !same_bits(tiles.front().second, block[0])) all_tiles_equal = false;
                tiles.emplace_back(c, block[0]);
                continue;
              }
              all_tiles_equal = false;
              // Without a buffer (data() allocates it unfilled): filling it first was a
              // tenth of the conversion.
              auto* leaf = new LeafT(openvdb::PartialCreate(), c, ValueT(0), /*active=*/false);
              std::memcpy(leaf->buffer().data(), block, sizeof block);
              if (full) {
                leaf->setValuesOn();
              } else {
                for (int lz = z0; lz < z1; ++lz)
                  for (int ly = y0; ly < y1; ++ly)
                    for (int lx = x0; lx < x1; ++lx) leaf->setActiveState(openvdb::Index((lx << 6) | (ly << 3) | lz), true);
              }
              tree.addLeaf(leaf);  // the tree owns it
            }
        if (all_tiles_equal && !tiles.empty()) {
          tree.addTile(2, Coord(int(rx), int(ry), int(rz)), tiles.front().second, true);
          ++counts.tiles;
          continue;
        }
        counts.tiles += std::int64_t(tiles.size());
        for (const auto& [c, v] : tiles) tree.addTile(1, c, v, true);
      }
  counts.leaves += std::int64_t(tree.leafCount());
  return grid;
}

// Exact decimal text of the ranges: %.17g reads back to the same double.
std::string ranges_text(const BrickRanges& r, std::size_t first, std::size_t count) {
  std::string s;
  s.reserve(count * 24);
  char number[64];
  for (std::size_t i = first; i < first + count; ++i)
    for (double v : {r.min[i], r.max[i]}) {
      std::snprintf(number, sizeof number, s.empty() ? "%.17g" : " %.17g", v);
      s += number;
    }
  return s;
}

// Grid index (i, j, k) to the world position of sample (i, j, k) - offset.
openvdb::math::Transform::Ptr index_to_world(const VolumeInfo& info, int offset) {
  const Vec3& s = info.spacing;
  openvdb::math::Transform::Ptr xf;
  if (info.direction != kIdentity) {
    // OpenVDB multiplies row vectors: row a is where index axis a goes, direction * spacing.
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    for (int a = 0; a < 3; ++a)
      for (int r = 0; r < 3; ++r) m(a, r) = info.direction[3 * r + a] * s[a];
    xf = openvdb::math::Transform::createLinearTransform(m);
  } else if (s[0] == s[1] && s[1] == s[2]) {
    xf = openvdb::math::Transform::createLinearTransform(s[0]);
  } else {
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    m.setToScale(openvdb::Vec3d(s[0], s[1], s[2]));
    xf = openvdb::math::Transform::createLinearTransform(m);
  }
  if (offset != 0) xf->preTranslate(openvdb::Vec3d(-offset));
  xf->postTranslate(openvdb::Vec3d(info.origin[0], info.origin[1], info.origin[2]));
  return xf;
}

void check_options(const VdbWriteOptions& o) {
  if (o.brick < 8 || o.brick % 8 != 0 || o.brick > 4096)
    throw Error(ErrorCode::InvalidArgument,
                "the brick size must be a multiple of 8 between 8 and 4096, got " + std::to_string(o.brick));
  if (o.tile != 0 && (o.tile < o.brick || o.tile % o.brick != 0 || o.tile > 4096))
    throw Error(ErrorCode::InvalidArgument, "the tile size must be a multiple of the brick size (" +
                                                std::to_string(o.brick) + ") up to 4096, got " + std::to_string(o.tile));
}

std::int64_t tile_size(const VdbWriteOptions& o) { return o.tile ? o.tile : vdb::tile_edge(o.brick); }

Dims tile_counts(const Dims& d, std::int64_t tile) {
  return {(d[0] + tile - 1) / tile, (d[1] + tile - 1) / tile, (d[2] + tile - 1) / tile};
}

template <class GridT>
void set_metadata(GridT& grid, const Box& box) {
  grid.insertMeta(vdb::kFormatKey, openvdb::Int32Metadata(vdb::kFormatVersion));
  grid.insertMeta(vdb::kBoxMinKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(box.lo[0]), int(box.lo[1]), int(box.lo[2]))));
  grid.insertMeta(vdb::kBoxMaxKey,
                  openvdb::Vec3IMetadata(openvdb::Vec3i(int(box.hi[0] - 1), int(box.hi[1] - 1), int(box.hi[2] - 1))));
}

template <class GridT>
void set_volume_metadata(GridT& grid, const VolumeInfo& info, const VdbWriteOptions& options,
                         const vdb::TileLayout& layout, std::int64_t grids) {
  const Dims& d = info.dims;
  grid.insertMeta(vdb::kDimsKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(d[0]), int(d[1]), int(d[2]))));
  grid.insertMeta(vdb::kTypeKey, openvdb::StringMetadata(voxel_type_name(info.type)));
  grid.insertMeta(vdb::kSpacingKey, openvdb::Vec3DMetadata(openvdb::Vec3d(info.spacing[0], info.spacing[1], info.spacing[2])));
  grid.insertMeta(vdb::kOriginKey, openvdb::Vec3DMetadata(openvdb::Vec3d(info.origin[0], info.origin[1], info.origin[2])));
  openvdb::Mat4d direction = openvdb::Mat4d::identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) direction(r, c) = info.direction[3 * r + c];
  grid.insertMeta(vdb::kDirectionKey, openvdb::Mat4DMetadata(direction));
  grid.insertMeta(vdb::kBrickKey, openvdb::Int32Metadata(int(options.brick)));
  grid.insertMeta(vdb::kTileKey, openvdb::Int32Metadata(int(layout.tile)));
  grid.insertMeta(vdb::kGridsKey, openvdb::Int32Metadata(int(grids)));
  grid.insertMeta(vdb::kApronBelowKey, openvdb::Int32Metadata(layout.apron.below));
  grid.insertMeta(vdb::kApronAboveKey, openvdb::Int32Metadata(layout.apron.above));
}

template <class T>
void write_tiles(SlabReader& reader, const VdbWriteOptions& options, GridStreamWriter& writer, VdbWriteReport& report,
                 const ProgressCallback& progress) {
  using GridT = vdb::StorageGrid<T>;
  const VolumeInfo& info = reader.info();
  const Dims& d = info.dims;
  const BrickGrid bricks(d, options.brick);
  const std::int64_t tile = tile_size(options);
  const vdb::TileLayout layout{tile, options.apron ? vdb::widest_apron() : vdb::Apron{}, /*beside=*/true};
  const Dims tiles = tile_counts(d, tile);
  const std::int64_t grid_count = tiles[0] * tiles[1] * tiles[2];
  BrickRanges ranges;
  ranges.brick = options.brick;
  ranges.counts = bricks.counts();
  ranges.min.assign(std::size_t(bricks.size()), 0.0);
  ranges.max.assign(std::size_t(bricks.size()), 0.0);
  const std::int64_t layer_bricks = bricks.counts()[0] * bricks.counts()[1];
  const std::size_t slice = std::size_t(reader.slice_bytes());
  const auto transform = index_to_world(info, layout.index_offset());
  // Tiles in flight: enough to keep every thread busy, few enough that their trees and
  // bytes stay small next to the slab of input.
  const std::size_t tokens = std::size_t(4 * tbb::info::default_concurrency());

  // The slices a tile layer's grids hold, apron included, and at least the next layer's
  // first, which the ranges of its last brick layer include. The slices the next layer
  // holds too stay for it.
  const std::int64_t above = std::max(layout.apron.above, 1);
  // Two slabs: while the tiles of one layer are built from one, the next layer's slices
  // are read into the other (and its ranges computed), on a thread of its own, instead of
  // between the layers with the other cores idle.
  struct Slab {
    Buffer<unsigned char> bytes;
    std::int64_t s0 = 0, s1 = 0;  // holds slices [s0, s1)
  };
  Slab slabs[2];
  for (Slab& slab : slabs) slab.bytes.resize(std::size_t(std::min(tile + layout.apron.below + above, d[2])) * slice);
  std::int64_t layers_done = 0;
  // Layer k's slices into `to`: those `from` (layer k - 1's) holds too copied, the rest read.
  const auto load = [&](std::int64_t k, Slab& to, const Slab& from) {
    const std::int64_t z0 = k * tile, z1 = std::min(z0 + tile, d[2]);
    const std::int64_t lo = layout.held_lo(k), hi = std::min(z1 + above, d[2]);
    to.s0 = to.s1 = lo;
    if (from.s1 > lo) {
      std::memcpy(to.bytes.data(), from.bytes.data() + std::size_t(lo - from.s0) * slice, std::size_t(from.s1 - lo) * slice);
      to.s1 = from.s1;
    }
    reader.read_slices(hi - to.s1, to.bytes.data() + std::size_t(to.s1 - to.s0) * slice);
    report.bytes_in += (hi - to.s1) * std::int64_t(slice);
    to.s1 = hi;
    // The ranges of the brick layers whose cells start in this tile layer.
    const std::int64_t have = std::min(z1 + 1, d[2]) - z0;  // slices from z0 the ranges read
    const std::int64_t layers = std::min(bricks.counts()[2] - layers_done, (have - 1 + options.brick - 1) / options.brick);
    if (layers > 0) {
      const VolumeView view{to.bytes.data() + std::size_t(z0 - to.s0) * slice, {d[0], d[1], have}, info.type, info.spacing,
                            info.origin};
      const BrickRanges part = compute_brick_ranges(*view_source(view), options.brick);
      const std::size_t n = std::size_t(layers * layer_bricks), at = std::size_t(layers_done * layer_bricks);
      std::copy_n(part.min.begin(), n, ranges.min.begin() + long(at));
      std::copy_n(part.max.begin(), n, ranges.max.begin() + long(at));
      layers_done += layers;
    }
  };
  std::int64_t written = 0;
  load(0, slabs[0], slabs[1]);
  for (std::int64_t k = 0; k < tiles[2]; ++k) {
    const Slab& current = slabs[k % 2];
    // Joined before `current` is refilled, and (the future's destructor) on a throw.
    std::future<void> ahead;
    if (k + 1 < tiles[2])
      ahead = std::async(std::launch::async, [&, k] { load(k + 1, slabs[(k + 1) % 2], current); });
    const std::int64_t z1 = std::min(k * tile + tile, d[2]);
    const std::int64_t lo = current.s0, s0 = current.s0;
    const T* samples = reinterpret_cast<const T*>(current.bytes.data());
    const unsigned char* slab_bytes = current.bytes.data();

    const std::int64_t layer_tiles = tiles[0] * tiles[1];
    // Tiles go through a pipeline: built and compressed in parallel, appended in file
    // order as soon as each is ready, so that appending overlaps the other tiles' work
    // (batches with a barrier left a core idle at every batch's end).
    struct Serialized {
      std::string bytes;
      std::uint64_t hash = 0;
      TileCounts counts;
    };
    std::int64_t next = 0;
    tbb::parallel_pipeline(
        tokens,
        tbb::make_filter<void, std::int64_t>(tbb::filter_mode::serial_in_order,
                                             [&](tbb::flow_control& fc) -> std::int64_t {
                                               if (next == layer_tiles) {
                                                 fc.stop();
                                                 return 0;
                                               }
                                               return next++;
                                             }) &
            tbb::make_filter<std::int64_t, std::shared_ptr<Serialized>>(
                tbb::filter_mode::parallel,
                [&](std::int64_t t) {
                  auto out = std::make_shared<Serialized>();
                  const std::int64_t i = t % tiles[0], j = t / tiles[0];
                  // The tile and its apron (vdb::TileLayout), so that a brick of cells
                  // inside the tile, read with its halo, reads one tile: the tile's
                  // own samples in the tree, the apron beside it.
                  const Box box{{layout.held_lo(i), layout.held_lo(j), lo},
                                {layout.held_hi(i, d[0]) + 1, layout.held_hi(j, d[1]) + 1, layout.held_hi(k, d[2]) + 1}};
                  const Box own{{layout.tree_lo(i), layout.tree_lo(j), layout.tree_lo(k)},
                                {layout.tree_hi(i, d[0]) + 1, layout.tree_hi(j, d[1]) + 1, layout.tree_hi(k, d[2]) + 1}};
                  typename GridT::Ptr grid =
                      build_tile<T, GridT>(samples, d, s0, own, layout.index_offset(), out->counts);
                  const std::int64_t index = written + t;
                  grid->setName(vdb::tile_grid_name(grid_count, i, j, k));
                  grid->setTransform(transform->copy());
                  set_metadata(*grid, box);
                  if (!(box.lo == own.lo && box.hi == own.hi)) {
                    std::string apron = apron_string(slab_bytes, d, s0, box, own, sizeof(T), options.compression);
                    out->counts.apron_bytes += std::int64_t(apron.size());
                    grid->insertMeta(vdb::kApronKey, openvdb::StringMetadata(std::move(apron)));
                  }
                  if (index == 0) set_volume_metadata(*grid, info, options, layout, grid_count);
                  if (index + 1 == grid_count)
                    grid->insertMeta(vdb::kRangesKey, openvdb::StringMetadata(ranges_text(ranges, 0, ranges.min.size())));
                  out->bytes = writer.serialize(grid);
                  out->hash = GridStreamWriter::content_hash(out->bytes);
                  return out;
                }) &
            tbb::make_filter<std::shared_ptr<Serialized>, void>(tbb::filter_mode::serial_in_order,
                                                                [&](const std::shared_ptr<Serialized>& tile_out) {
                                                                  writer.append(std::move(tile_out->bytes), tile_out->hash);
                                                                  report.leaves += tile_out->counts.leaves;
                                                                  report.tiles += tile_out->counts.tiles;
                                                                  report.apron_bytes += tile_out->counts.apron_bytes;
                                                                }));
    written += layer_tiles;
    if (ahead.valid()) ahead.get();  // rethrows what reading threw
    if (progress && !progress(double(z1) / double(d[2])))
      throw Error(ErrorCode::Cancelled, "conversion cancelled");
  }
  report.grids = grid_count;
  report.tile = tile;
  report.bricks = bricks.size();
}

}  // namespace

const char* vdb_compression_name(VdbCompression c) noexcept {
  switch (c) {
    case VdbCompression::Blosc: return "blosc";
    case VdbCompression::Zip: return "zip";
    case VdbCompression::None: return "none";
  }
  return "?";
}

std::optional<VdbCompression> parse_vdb_compression(std::string_view name) noexcept {
  for (VdbCompression c : {VdbCompression::Blosc, VdbCompression::Zip, VdbCompression::None})
    if (name == vdb_compression_name(c)) return c;
  return std::nullopt;
}

VdbWriteReport convert_to_vdb(const std::string& input, const ReadOptions& read_options, const std::string& output,
                              const VdbWriteOptions& options, const ProgressCallback& progress) {
  if (!ends_with_nocase(output, ".vdb"))
    throw Error(ErrorCode::InvalidArgument, "the output " + output + " must end with .vdb");
  check_options(options);
  const auto start = std::chrono::steady_clock::now();
  vdb::initialize();
  const std::uint32_t flags = compression_flags(options.compression);
  const std::unique_ptr<SlabReader> reader = SlabReader::open(input, read_options);
  const VolumeInfo& info = reader->info();
  for (std::int64_t n : info.dims)
    if (n > std::numeric_limits<std::int32_t>::max() - 256)
      throw Error(ErrorCode::Unsupported, input + ": dims " + std::to_string(info.dims[0]) + " x " +
                                              std::to_string(info.dims[1]) + " x " + std::to_string(info.dims[2]) +
                                              " exceed OpenVDB's 32-bit coordinates");
  AtomicFile file(output);  // an unwritable output fails before any work
  AtomicFileBuf buffer(file);
  std::ostream os(&buffer);
  os.exceptions(std::ios::badbit | std::ios::failbit);  // rethrows AtomicFile's Error
  VdbWriteReport report;
  report.dims = info.dims;
  report.type = info.type;
  try {
    const Dims tiles = tile_counts(info.dims, tile_size(options));
    const std::int64_t grids = tiles[0] * tiles[1] * tiles[2];
    if (grids > std::numeric_limits<std::int32_t>::max())
      throw Error(ErrorCode::Unsupported, input + ": too many tiles for one OpenVDB file: use a larger --brick");
    GridStreamWriter writer(os, flags, std::int32_t(grids),
                            options.index ? std::optional<std::array<std::int64_t, 3>>({tiles[0], tiles[1], tiles[2]})
                                          : std::nullopt);
    with_voxel_type(info.type, [&](auto tag) {
      write_tiles<voxel_of<decltype(tag)>>(*reader, options, writer, report, progress);
    });
    writer.finish();
  } catch (const openvdb::Exception& e) {
    throw Error(ErrorCode::Internal, output + ": OpenVDB failed to write: " + vdb::one_line(e.what()));
  }
  report.bytes_out = std::int64_t(buffer.size());
  file.commit();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.mb_per_second = report.seconds > 0 ? double(report.bytes_in) / 1e6 / report.seconds : 0.0;
  return report;
}

}  // namespace eg::io
