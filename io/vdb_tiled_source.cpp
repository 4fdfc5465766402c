// The source over a converted file (io/vdb_volume.h): a box is copied out of the fewest
// tiles whose held samples (apron included) cover it, one tile when it fits in one, each
// tile grid read whole on first use, decoded into a dense array of the volume's voxel
// type and kept in a byte-bounded cache.
#include <array>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "engine/brick_grid.h"
#include "engine/voxel_dispatch.h"
#include "io/tile_cache.h"
#include "io/vdb_apron.h"
#include "io/vdb_box_copy.h"
#include "io/vdb_sources.h"
#include "io/vdb_tree_decode.h"
#include "io/volume_payload.h"
#include "io/volume_sources.h"

namespace eg::io::vdb {

namespace {

template <class M>
const M* meta(const openvdb::MetaMap& m, const char* key) {
  return m.getMetadata<M>(key).get();
}

class TiledSource final : public VolumeSource {
 public:
  TiledSource(const std::string& path, const ReadOptions& options, std::shared_ptr<const ArchiveReader> reader,
              const openvdb::GridBase& first)
      : path_(path), reader_(std::move(reader)), cache_bytes_(options.cache_bytes ? options.cache_bytes : kDefaultCache),
        cache_(cache_bytes_) {
    read_layout(first);
    if (options.spacing) info_.spacing = *options.spacing;
    if (options.origin) info_.origin = *options.origin;
  }

  const VolumeInfo& info() const override { return info_; }

  std::optional<BrickRanges> stored_ranges(std::int64_t brick) const override {
    if (!ranges_ || ranges_->brick != brick) return std::nullopt;
    return ranges_;
  }

  std::uint64_t file_bytes_read() const override { return file_bytes_.load(); }
  std::size_t cache_bytes() const override { return cache_bytes_; }

  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    const Dims n = checked_box(info_, lo, hi);
    out.resize(std::size_t(n[0] * n[1] * n[2]) * voxel_size(info_.type));
    std::array<std::vector<Span>, 3> spans;
    for (int a = 0; a < 3; ++a) spans[a] = cover(a, lo[a], hi[a]);
    reading(path_, [&] {
      for (const Span& z : spans[2])
        for (const Span& y : spans[1])
          for (const Span& x : spans[0]) copy_from_tile({x.tile, y.tile, z.tile}, {x.lo, y.lo, z.lo},
                                                        {x.hi - x.lo + 1, y.hi - y.lo + 1, z.hi - z.lo + 1}, lo, n, out);
    });
  }

 private:
  static constexpr std::size_t kDefaultCache = std::size_t(256) << 20;

  // A tile's samples, decoded into the volume's own voxel type (x fastest): a quarter of
  // the grid's memory for 8-bit data, and a box copies out of it by rows.
  struct DenseTile {
    Dims lo{0, 0, 0}, n{0, 0, 0};
    Buffer<unsigned char> samples;
  };

  // Samples [lo, hi] of one axis taken from one tile.
  struct Span {
    std::int64_t tile, lo, hi;
  };

  // Samples [lo, hi] of `axis` cut into spans of the fewest tiles: from each span's first
  // sample, the tile among those holding it that holds the most past it (the last one:
  // tiles' held ranges grow with their index). A box that fits in one tile's held
  // samples is then one span on every axis, and every sample comes from exactly one tile.
  std::vector<Span> cover(int axis, std::int64_t lo, std::int64_t hi) const {
    std::vector<Span> spans;
    for (std::int64_t s = lo; s <= hi;) {
      std::int64_t t = s / layout_.tile;
      while (t + 1 < tiles_[axis] && layout_.held_lo(t + 1) <= s) ++t;
      const std::int64_t end = std::min(hi, layout_.held_hi(t, info_.dims[axis]));
      spans.push_back({t, s, end});
      s = end + 1;
    }
    return spans;
  }

  // Box [a, a + part) of the volume, inside tile t's held samples, into out (the box
  // [lo, lo + n)), from the cached tile.
  void copy_from_tile(const Dims& t, const Dims& a, const Dims& part, const Dims& lo, const Dims& n,
                      Buffer<unsigned char>& out) const {
    const std::size_t vs = voxel_size(info_.type);
    unsigned char* dst = out.data() + std::size_t(((a[2] - lo[2]) * n[1] + (a[1] - lo[1])) * n[0] + (a[0] - lo[0])) * vs;
    const std::shared_ptr<const DenseTile> tile = tile_samples(t);
    const std::size_t row = std::size_t(part[0]) * vs;
    for (std::int64_t z = 0; z < part[2]; ++z)
      for (std::int64_t y = 0; y < part[1]; ++y) {
        const std::int64_t from = ((a[2] + z - tile->lo[2]) * tile->n[1] + (a[1] + y - tile->lo[1])) * tile->n[0] +
                                  (a[0] - tile->lo[0]);
        std::memcpy(dst + std::size_t(z * n[0] * n[1] + y * n[0]) * vs, tile->samples.data() + std::size_t(from) * vs, row);
      }
  }

  std::size_t tile_index(const Dims& t) const { return std::size_t((t[2] * tiles_[1] + t[1]) * tiles_[0] + t[0]); }

  // Box [a, a + part) of `grid`, in the volume's voxel type, into dst (rows of `row`,
  // slices of `slice` samples).
  void copy_grid(const openvdb::GridBase& grid, const Dims& a, const Dims& part, unsigned char* dst, std::int64_t row,
                 std::int64_t slice) const {
    with_voxel_type(info_.type, [&](auto tag) {
      using T = voxel_of<decltype(tag)>;
      copy_box(static_cast<const StorageGrid<T>&>(grid), Coord(int(a[0]), int(a[1]), int(a[2])), part,
               reinterpret_cast<T*>(dst), row, slice);
    });
  }

  // Tile t's held samples, apron included (in sample indices); with `tree_only`, the
  // samples its tree holds (all but format 4's apron).
  IndexBox held_box(const Dims& t, bool tree_only = false) const {
    IndexBox box;
    for (int axis = 0; axis < 3; ++axis) {
      box.lo[axis] = tree_only ? layout_.tree_lo(t[axis]) : layout_.held_lo(t[axis]);
      box.hi[axis] = tree_only ? layout_.tree_hi(t[axis], info_.dims[axis]) : layout_.held_hi(t[axis], info_.dims[axis]);
    }
    return box;
  }
  IndexBox tree_box(const Dims& t) const { return held_box(t, true); }

  // Where tile t's nodes must lie, in grid indices.
  IndexBox nodes_box(const Dims& t) const {
    IndexBox nodes = tree_box(t);
    for (int axis = 0; axis < 3; ++axis) {
      nodes.lo[axis] += layout_.index_offset();
      nodes.hi[axis] += layout_.index_offset();
    }
    return nodes;
  }

  // The bytes of tile t's grid, read.
  void count_read(const Dims& t) const {
    const auto& gd = reader_->grids()[tile_index(t)];
    file_bytes_ += std::uint64_t(gd.getEndPos() - gd.getGridPos());
  }

  // Tile t's grid, with its box checked against the tile's.
  openvdb::GridBase::Ptr load_grid(const Dims& t) const {
    const openvdb::GridBase::Ptr grid = reader_->read_grid(tile_index(t), nodes_box(t));
    count_read(t);
    check_box(*grid, t);
    return grid;
  }

  // Format 4: the apron of `grid` (tile t, whose held samples `tile` receives) from its
  // kApronKey string into `tile`.
  void copy_apron(const openvdb::GridBase& grid, const Dims& t, DenseTile& tile) const {
    const IndexBox held = held_box(t), own = tree_box(t);
    if (held.lo == own.lo && held.hi == own.hi) return;
    const auto* stored = meta<openvdb::StringMetadata>(grid, kApronKey);
    if (!stored) bad_metadata("grid '" + grid.getName() + "' lacks its apron (" + kApronKey + ")");
    const std::size_t vs = voxel_size(info_.type);
    Buffer<unsigned char> bytes(std::size_t(apron_samples(held, own)) * vs);
    if (const auto problem = decode_apron(stored->value(), bytes.data(), bytes.size()))
      bad_metadata("grid '" + grid.getName() + "': " + *problem);
    const unsigned char* from = bytes.data();
    for_each_apron_run(held, own, [&](std::int64_t z, std::int64_t y, std::int64_t x0, std::int64_t count) {
      const std::size_t n = std::size_t(count) * vs;
      std::memcpy(tile.samples.data() + std::size_t(((z - held.lo[2]) * tile.n[1] + (y - held.lo[1])) * tile.n[0] +
                                                    (x0 - held.lo[0])) * vs,
                  from, n);
      from += n;
    });
  }

  // That grid `grid` of tile t holds the samples the layout gives it.
  void check_box(const openvdb::GridBase& grid, const Dims& t) const {
    const IndexBox held = held_box(t);
    const auto* lo = meta<openvdb::Vec3IMetadata>(grid, kBoxMinKey);
    const auto* hi = meta<openvdb::Vec3IMetadata>(grid, kBoxMaxKey);
    for (int axis = 0; axis < 3; ++axis)
      if (!lo || !hi || lo->value()[axis] != held.lo[axis] || hi->value()[axis] != held.hi[axis])
        bad_metadata("grid '" + grid.getName() + "' does not hold the box of its tile");
  }

  // Tile t, whole, from the cache or read into it.
  std::shared_ptr<const DenseTile> tile_samples(const Dims& t) const {
    return cache_.get(tile_index(t), [&] {
      auto tile = std::make_shared<DenseTile>();
      const IndexBox held = held_box(t), tree = tree_box(t);
      Dims at{}, part{};  // the tree's box: where in grid indices, how many samples
      for (int axis = 0; axis < 3; ++axis) {
        tile->lo[axis] = held.lo[axis];
        tile->n[axis] = held.hi[axis] - held.lo[axis] + 1;
        at[axis] = tree.lo[axis] + layout_.index_offset();
        part[axis] = tree.hi[axis] - tree.lo[axis] + 1;
      }
      const Dims& n = tile->n;
      const std::size_t vs = voxel_size(info_.type);
      tile->samples.resize(std::size_t(n[0] * n[1] * n[2]) * vs);
      unsigned char* dst = tile->samples.data() +
                           std::size_t(((tree.lo[2] - held.lo[2]) * n[1] + (tree.lo[1] - held.lo[1])) * n[0] +
                                       (tree.lo[0] - held.lo[0])) * vs;
      // Format 4's trees are decoded straight into the tile (io/vdb_tree_decode.h); a
      // grid the decoder does not take, and older formats, through OpenVDB's tree.
      bool decoded = false;
      if (layout_.beside && !reader_->grids()[tile_index(t)].saveFloatAsHalf()) {
        reader_->with_tree_bytes(tile_index(t), nodes_box(t), [&](const openvdb::GridBase& grid, std::string_view bytes,
                                                                  std::uint32_t compression) {
          check_box(grid, t);
          decoded = decode_tree(bytes, compression, at, part, dst, n);
          if (decoded) copy_apron(grid, t, *tile);
        });
        count_read(t);
      }
      if (!decoded) {
        const openvdb::GridBase::Ptr grid = load_grid(t);
        copy_grid(*grid, at, part, dst, n[0], n[0] * n[1]);
        if (layout_.beside) copy_apron(*grid, t, *tile);
      }
      const std::size_t bytes = tile->samples.size() + sizeof(DenseTile);
      return std::make_pair(std::shared_ptr<const DenseTile>(std::move(tile)), bytes);
    });
  }

  // The tree's box [at, at + part) (grid indices) decoded from its bytes into dst (rows
  // of n[0], slices of n[0] n[1]); false if the decoder does not take the grid.
  bool decode_tree(std::string_view bytes, std::uint32_t compression, const Dims& at, const Dims& part,
                   unsigned char* dst, const Dims& n) const {
    return with_voxel_type(info_.type, [&](auto tag) {
      using T = voxel_of<decltype(tag)>;
      using V = typename StorageGrid<T>::ValueType;
      const Coord lo{int(at[0]), int(at[1]), int(at[2])};
      const Coord hi(int(at[0] + part[0] - 1), int(at[1] + part[1] - 1), int(at[2] + part[2] - 1));
      return TreeDecoder<V, T>(bytes, compression, lo, hi, reinterpret_cast<T*>(dst), n[0], n[0] * n[1]).run();
    });
  }

  void read_layout(const openvdb::GridBase& first) {
    const auto* version = meta<openvdb::Int32Metadata>(first, kFormatKey);
    if (version->value() > kFormatVersion)
      fail(ErrorCode::Unsupported, path_,
           "written by a newer edgegroups (format " + std::to_string(version->value()) + ")");
    if (version->value() < kOldestReadFormat)
      fail(ErrorCode::Unsupported, path_,
           "written by an older edgegroups (format " + std::to_string(version->value()) +
               "): convert the volume again with `edgegroups brick`");
    const auto* dims = meta<openvdb::Vec3IMetadata>(first, kDimsKey);
    const auto* type = meta<openvdb::StringMetadata>(first, kTypeKey);
    const auto* spacing = meta<openvdb::Vec3DMetadata>(first, kSpacingKey);
    const auto* origin = meta<openvdb::Vec3DMetadata>(first, kOriginKey);
    const auto* brick = meta<openvdb::Int32Metadata>(first, kBrickKey);
    const auto* tile = meta<openvdb::Int32Metadata>(first, kTileKey);
    const auto* count = meta<openvdb::Int32Metadata>(first, kGridsKey);
    const auto voxel_type = type ? parse_voxel_type(type->value()) : std::nullopt;
    // Brick and tile sizes as the writer allows them (io/vdb_writer.cpp, check_options): a
    // tile is decoded whole, so its size bounds the memory a read takes.
    if (!dims || !voxel_type || !spacing || !origin || !brick || !tile || !count || brick->value() < 8 ||
        brick->value() % 8 != 0 || brick->value() > 4096 || tile->value() < brick->value() ||
        tile->value() % brick->value() != 0 || tile->value() > 4096)
      bad_metadata("missing or inconsistent edgegroups metadata");
    layout_.tile = tile->value();
    layout_.apron = version->value() == 2 ? kFormat2Apron : read_apron(first);
    layout_.beside = version->value() >= kFirstApronBesideFormat;
    std::int64_t expected = 1;
    for (int a = 0; a < 3; ++a) {
      info_.dims[a] = dims->value()[a];
      info_.spacing[a] = spacing->value()[a];
      info_.origin[a] = origin->value()[a];
      // Grid indices (sample + apron below) are OpenVDB's 32-bit coordinates.
      if (info_.dims[a] < 1 || info_.dims[a] > std::numeric_limits<std::int32_t>::max() - 8 - layout_.apron.below)
        bad_metadata("bad edgegroups_dims");
      tiles_[a] = (info_.dims[a] + layout_.tile - 1) / layout_.tile;
      if (__builtin_mul_overflow(expected, tiles_[a], &expected)) bad_metadata("bad edgegroups_dims");
    }
    info_.type = *voxel_type;
    volume_bytes(path_, info_.dims, info_.type);  // the byte count must not overflow
    if (const auto* direction = meta<openvdb::Mat4DMetadata>(first, kDirectionKey))  // absent: axis-aligned
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) info_.direction[3 * r + c] = direction->value()(r, c);
    const auto& grids = reader_->grids();
    if (count->value() != expected || std::int64_t(grids.size()) != expected)
      bad_metadata("the file holds " + std::to_string(grids.size()) + " grids, its tiles need " +
                   std::to_string(expected));
    const std::string grid_type = with_voxel_type(info_.type, [](auto tag) {
      return StorageGrid<voxel_of<decltype(tag)>>::gridType();
    });
    std::size_t g = 0;
    for (std::int64_t k = 0; k < tiles_[2]; ++k)
      for (std::int64_t j = 0; j < tiles_[1]; ++j)
        for (std::int64_t i = 0; i < tiles_[0]; ++i, ++g) {
          if (grids[g].gridName() != tile_grid_name(expected, i, j, k))
            bad_metadata("grid " + std::to_string(g) + " is '" + grids[g].gridName() + "', not the grid of tile " +
                         tile_grid_name(expected, i, j, k));
          if (grids[g].gridType() != grid_type)
            bad_metadata("grid '" + grids[g].gridName() + "' is not the grid type of " + type->value() + " voxels");
        }
    const openvdb::GridBase::Ptr last = reader_->read_metadata(grids.size() - 1);
    if (const auto* text = meta<openvdb::StringMetadata>(*last, kRangesKey))
      ranges_ = parse_ranges(text->value(), brick->value());
    // The layout (tile and apron keys) against the boxes of the first and the last tile,
    // here, before any read: a grid that fails this check while other threads read their
    // tiles left OpenVDB trees unfreed (LeakSanitizer), and a layout that does not match
    // its grids is one bad file, better said at once.
    check_box(first, {0, 0, 0});
    check_box(*last, {tiles_[0] - 1, tiles_[1] - 1, tiles_[2] - 1});
  }

  // The apron widths of formats 3 and 4: each at most a tile (a tile's held samples, which a read
  // decodes whole, stay within (3 tile)^3).
  Apron read_apron(const openvdb::GridBase& first) const {
    const auto* below = meta<openvdb::Int32Metadata>(first, kApronBelowKey);
    const auto* above = meta<openvdb::Int32Metadata>(first, kApronAboveKey);
    if (!below || !above) bad_metadata("missing edgegroups_apron_below or edgegroups_apron_above");
    for (const auto* width : {below, above})
      if (width->value() < 0 || width->value() > layout_.tile)
        bad_metadata("bad apron width " + std::to_string(width->value()) + " for tiles of " +
                     std::to_string(layout_.tile));
    return {below->value(), above->value()};
  }

  BrickRanges parse_ranges(const std::string& text, int brick) const {
    if (brick < 1) bad_metadata("bad edgegroups_brick " + std::to_string(brick));
    const BrickGrid grid(info_.dims, brick);
    BrickRanges r;
    r.brick = brick;
    r.counts = grid.counts();
    const std::size_t n = std::size_t(grid.size());
    if (n > text.size() / 2)  // two numbers per brick, each at least a digit and a blank
      bad_metadata("edgegroups_brick_ranges holds fewer than " + std::to_string(2 * n) + " numbers");
    r.min.resize(n);
    r.max.resize(n);
    const char* p = text.c_str();
    for (std::size_t i = 0; i < 2 * n; ++i) {
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p) bad_metadata("edgegroups_brick_ranges holds fewer than " + std::to_string(2 * n) + " numbers");
      (i % 2 ? r.max : r.min)[i / 2] = v;
      p = end;
    }
    while (*p == ' ') ++p;
    if (*p) bad_metadata("edgegroups_brick_ranges holds more than " + std::to_string(2 * n) + " numbers");
    return r;
  }

  [[noreturn]] void bad_metadata(const std::string& problem) const { fail(ErrorCode::InvalidInput, path_, problem); }

  std::string path_;
  std::shared_ptr<const ArchiveReader> reader_;
  VolumeInfo info_;
  std::optional<BrickRanges> ranges_;
  TileLayout layout_;
  Dims tiles_{1, 1, 1};
  std::size_t cache_bytes_;
  mutable TileCache<DenseTile> cache_;
  mutable std::atomic<std::uint64_t> file_bytes_{0};
};

}  // namespace

std::unique_ptr<VolumeSource> open_tiled_source(const std::string& path, const ReadOptions& options,
                                                std::shared_ptr<const ArchiveReader> reader,
                                                const openvdb::GridBase& first) {
  return std::make_unique<TiledSource>(path, options, std::move(reader), first);
}

}  // namespace eg::io::vdb
