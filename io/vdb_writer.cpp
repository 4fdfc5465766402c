// convert_to_vdb: a volume file, read a z-slab at a time, written as one .vdb holding one
// grid per slab (io/vdb_volume.h explains the layout and why).
#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/io.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <ostream>
#include <streambuf>
#include <vector>

#include "accel/brick_grid.h"
#include "accel/brick_ranges.h"
#include "engine/voxel_dispatch.h"
#include "io/atomic_file.h"
#include "io/vdb_grid.h"
#include "io/vdb_volume.h"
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
// file metadata, grid count, grids) one grid at a time, so only one slab's tree exists.
class GridStreamWriter : public openvdb::io::Archive {
 public:
  GridStreamWriter(std::ostream& os, std::uint32_t compression, std::int32_t grid_count)
      : os_(os), expected_(grid_count), stream_metadata_(new openvdb::io::StreamMetadata) {
    setCompression(compression);
    openvdb::io::setStreamMetadataPtr(os_, stream_metadata_, /*transfer=*/false);
    openvdb::io::setDataCompression(os_, compression);
    openvdb::io::setWriteGridStatsMetadata(os_, isGridStatsMetadataEnabled());
    writeHeader(os_, /*seekable=*/true);
    openvdb::MetaMap().writeMeta(os_);
    os_.write(reinterpret_cast<const char*>(&grid_count), sizeof grid_count);
  }

  void append(const openvdb::GridBase::ConstPtr& grid) {
    openvdb::io::GridDescriptor descriptor(grid->getName(), grid->type(), grid->saveFloatAsHalf());
    writeGrid(descriptor, grid, os_, /*seekable=*/true);
    openvdb::io::setDataCompression(os_, compression());  // writeGrid narrows it per grid
    ++written_;
  }

  void finish() {
    if (written_ != expected_)
      throw Error(ErrorCode::Internal, "wrote " + std::to_string(written_) + " of " + std::to_string(expected_) + " grids");
    os_.flush();
  }

 private:
  std::ostream& os_;
  std::int32_t expected_;
  std::int32_t written_ = 0;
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

// One 128^3 region of a slab (the extent of the lowest internal node): its leaves and
// 8^3 tiles, or one tile for the whole region.
template <class GridT>
struct Region {
  using ValueT = typename GridT::ValueType;
  using LeafT = typename GridT::TreeType::LeafNodeType;
  Coord origin;
  std::vector<std::unique_ptr<LeafT>> leaves;  // released to the tree
  std::vector<std::pair<Coord, ValueT>> tiles;
  bool whole = false;  // one tile of tiles.front().second
};

template <class V>
bool same_bits(const V& a, const V& b) {
  return std::memcmp(&a, &b, sizeof(V)) == 0;
}

// The samples z in [z0, z1) of `slices` (which start at z0) as 128^3 regions.
template <class T, class GridT>
void build_region(const T* slices, const Dims& dims, std::int64_t z0, std::int64_t z1, Region<GridT>& r) {
  using ValueT = typename GridT::ValueType;
  using LeafT = typename GridT::TreeType::LeafNodeType;
  constexpr int kRegion = 128;
  const std::int64_t X = dims[0], Y = dims[1];
  const Coord& o = r.origin;
  const bool region_full = o.x() + kRegion <= X && o.y() + kRegion <= Y && o.z() >= z0 && o.z() + kRegion <= z1;
  bool all_tiles_equal = region_full;
  ValueT block[512];
  for (std::int64_t bz = std::max<std::int64_t>(o.z(), z0); bz < std::min<std::int64_t>(o.z() + kRegion, z1); bz += 8)
    for (std::int64_t by = o.y(); by < std::min<std::int64_t>(o.y() + kRegion, Y); by += 8)
      for (std::int64_t bx = o.x(); bx < std::min<std::int64_t>(o.x() + kRegion, X); bx += 8) {
        const int nx = int(std::min<std::int64_t>(8, X - bx)), ny = int(std::min<std::int64_t>(8, Y - by)),
                  nz = int(std::min<std::int64_t>(8, z1 - bz));
        const bool full = nx == 8 && ny == 8 && nz == 8;
        if (!full) std::fill(block, block + 512, ValueT(0));
        for (int lz = 0; lz < nz; ++lz)
          for (int ly = 0; ly < ny; ++ly) {
            const T* row = slices + ((bz + lz - z0) * Y + (by + ly)) * X + bx;
            for (int lx = 0; lx < nx; ++lx) block[(lx << 6) | (ly << 3) | lz] = ValueT(row[lx]);
          }
        const Coord c{int(bx), int(by), int(bz)};
        bool uniform = full;
        for (int i = 1; uniform && i < 512; ++i) uniform = same_bits(block[i], block[0]);
        if (uniform) {
          if (all_tiles_equal && !r.tiles.empty() && !same_bits(r.tiles.front().second, block[0])) all_tiles_equal = false;
          r.tiles.emplace_back(c, block[0]);
          continue;
        }
        all_tiles_equal = false;
        auto leaf = std::make_unique<LeafT>(c, ValueT(0), /*active=*/false);
        std::memcpy(leaf->buffer().data(), block, sizeof block);
        if (full) {
          leaf->setValuesOn();
        } else {
          for (int lz = 0; lz < nz; ++lz)
            for (int ly = 0; ly < ny; ++ly)
              for (int lx = 0; lx < nx; ++lx) leaf->setActiveState(openvdb::Index((lx << 6) | (ly << 3) | lz), true);
        }
        r.leaves.push_back(std::move(leaf));
      }
  r.whole = all_tiles_equal && !r.tiles.empty();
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

openvdb::math::Transform::Ptr index_to_world(const VolumeInfo& info) {
  const Vec3& s = info.spacing;
  openvdb::math::Transform::Ptr xf;
  if (s[0] == s[1] && s[1] == s[2]) {
    xf = openvdb::math::Transform::createLinearTransform(s[0]);
  } else {
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    m.setToScale(openvdb::Vec3d(s[0], s[1], s[2]));
    xf = openvdb::math::Transform::createLinearTransform(m);
  }
  xf->postTranslate(openvdb::Vec3d(info.origin[0], info.origin[1], info.origin[2]));
  return xf;
}

struct SlabPlan {
  std::int64_t depth = 0;  // samples per slab in z (whole brick layers, or all of z)
  std::int64_t count = 0;
};

SlabPlan plan_slabs(const Dims& d, std::int64_t brick, std::int64_t slab_voxels) {
  const std::int64_t layer = d[0] * d[1] * brick;
  const std::int64_t layers = std::max<std::int64_t>(1, slab_voxels / std::max<std::int64_t>(1, layer));
  SlabPlan p;
  p.depth = layers > (d[2] + brick - 1) / brick ? d[2] : layers * brick;
  p.count = (d[2] + p.depth - 1) / p.depth;
  return p;
}

void check_options(const VdbWriteOptions& o) {
  if (o.brick < 8 || o.brick % 8 != 0 || o.brick > 4096)
    throw Error(ErrorCode::InvalidArgument,
                "the brick size must be a multiple of 8 between 8 and 4096, got " + std::to_string(o.brick));
  if (o.slab_voxels < 1) throw Error(ErrorCode::InvalidArgument, "the slab size must be at least one voxel");
}

template <class T>
void write_slabs(SlabReader& reader, const VdbWriteOptions& options, GridStreamWriter& writer, VdbWriteReport& report,
                 const ProgressCallback& progress) {
  using GridT = vdb::StorageGrid<T>;
  const VolumeInfo& info = reader.info();
  const Dims& d = info.dims;
  const BrickGrid bricks(d, options.brick);
  const SlabPlan plan = plan_slabs(d, options.brick, options.slab_voxels);
  BrickRanges ranges;
  ranges.brick = options.brick;
  ranges.counts = bricks.counts();
  ranges.min.assign(std::size_t(bricks.size()), 0.0);
  ranges.max.assign(std::size_t(bricks.size()), 0.0);
  const std::int64_t layer_bricks = bricks.counts()[0] * bricks.counts()[1];
  const std::size_t slice = std::size_t(reader.slice_bytes());
  const auto transform = index_to_world(info);

  // Slices [z0, z1] of the slab: its own and the next slab's first, which the ranges of
  // its last brick layer include. That slice stays for the next slab.
  Buffer<unsigned char> slab(std::size_t(std::min(plan.depth + 1, d[2])) * slice);
  std::int64_t carried = 0;  // slices already at the front of `slab`
  std::int64_t layers_done = 0;
  for (std::int64_t s = 0; s < plan.count; ++s) {
    const std::int64_t z0 = s * plan.depth, z1 = std::min(z0 + plan.depth, d[2]);
    const std::int64_t have = std::min(z1 + 1, d[2]) - z0;
    reader.read_slices(have - carried, slab.data() + std::size_t(carried) * slice);
    report.bytes_in += (have - carried) * std::int64_t(slice);
    const T* samples = reinterpret_cast<const T*>(slab.data());

    // The ranges of the brick layers whose cells start in this slab.
    const std::int64_t layers = std::min(bricks.counts()[2] - layers_done, (have - 1 + options.brick - 1) / options.brick);
    if (layers > 0) {
      const VolumeView view{slab.data(), {d[0], d[1], have}, info.type, info.spacing, info.origin};
      const BrickRanges part = compute_brick_ranges(*view_source(view), options.brick);
      const std::size_t n = std::size_t(layers * layer_bricks), at = std::size_t(layers_done * layer_bricks);
      std::copy_n(part.min.begin(), n, ranges.min.begin() + long(at));
      std::copy_n(part.max.begin(), n, ranges.max.begin() + long(at));
      layers_done += layers;
    }

    // The slab's tree, built region by region in parallel, assembled serially.
    std::vector<Region<GridT>> regions;
    for (std::int64_t rz = z0 / 128 * 128; rz < z1; rz += 128)
      for (std::int64_t ry = 0; ry < d[1]; ry += 128)
        for (std::int64_t rx = 0; rx < d[0]; rx += 128) regions.emplace_back().origin = Coord(int(rx), int(ry), int(rz));
    tbb::parallel_for(std::size_t(0), regions.size(),
                      [&](std::size_t i) { build_region<T, GridT>(samples, d, z0, z1, regions[i]); });
    typename GridT::Ptr grid = GridT::create(typename GridT::ValueType(0));
    auto& tree = grid->tree();
    for (Region<GridT>& r : regions) {
      if (r.whole) {
        tree.addTile(2, r.origin, r.tiles.front().second, true);
        ++report.tiles;
        continue;
      }
      report.leaves += std::int64_t(r.leaves.size());
      report.tiles += std::int64_t(r.tiles.size());
      for (auto& leaf : r.leaves) tree.addLeaf(leaf.release());
      r.leaves.clear();
      for (const auto& [c, v] : r.tiles) tree.addTile(1, c, v, true);
    }
    regions.clear();

    char name[48];
    std::snprintf(name, sizeof name, "density_slab%03lld", static_cast<long long>(s));
    grid->setName(plan.count == 1 ? std::string("density") : std::string(name));
    grid->setTransform(transform->copy());
    grid->insertMeta(vdb::kFormatKey, openvdb::Int32Metadata(vdb::kFormatVersion));
    grid->insertMeta(vdb::kDimsKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(d[0]), int(d[1]), int(d[2]))));
    grid->insertMeta(vdb::kTypeKey, openvdb::StringMetadata(voxel_type_name(info.type)));
    grid->insertMeta(vdb::kSpacingKey, openvdb::Vec3DMetadata(openvdb::Vec3d(info.spacing[0], info.spacing[1], info.spacing[2])));
    grid->insertMeta(vdb::kOriginKey, openvdb::Vec3DMetadata(openvdb::Vec3d(info.origin[0], info.origin[1], info.origin[2])));
    grid->insertMeta(vdb::kBrickKey, openvdb::Int32Metadata(int(options.brick)));
    grid->insertMeta(vdb::kSlabsKey, openvdb::Int32Metadata(int(plan.count)));
    grid->insertMeta(vdb::kSlabKey, openvdb::Int32Metadata(int(s)));
    grid->insertMeta(vdb::kSlabZKey, openvdb::Vec2IMetadata(openvdb::Vec2i(int(z0), int(z1))));
    if (s + 1 == plan.count)
      grid->insertMeta(vdb::kRangesKey, openvdb::StringMetadata(ranges_text(ranges, 0, ranges.min.size())));
    writer.append(grid);
    grid.reset();  // freed before the next slab is read

    if (have > z1 - z0) std::memmove(slab.data(), slab.data() + std::size_t(z1 - z0) * slice, slice);
    carried = have - (z1 - z0);
    if (progress && !progress(double(z1) / double(d[2])))
      throw Error(ErrorCode::Cancelled, "conversion cancelled");
  }
  report.slabs = plan.count;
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
  check_options(options);
  const auto start = std::chrono::steady_clock::now();
  openvdb::initialize();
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
    GridStreamWriter writer(os, flags, std::int32_t(plan_slabs(info.dims, options.brick, options.slab_voxels).count));
    with_voxel_type(info.type, [&](auto tag) {
      write_slabs<voxel_of<decltype(tag)>>(*reader, options, writer, report, progress);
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
