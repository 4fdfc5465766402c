// The apron of a converted .vdb (format 3, io/vdb_volume.h): each tile grid holds the
// samples a brick inside it reads with the widest halo (vdb::widest_apron), so a
// default-mode extraction out of core reads each active tile once and no other; a box
// that fits in one tile's held samples reads that one tile, and boxes crossing tile
// corners are exact; files of format 2 (one sample above, none below) still read the
// same; hostile apron metadata is refused with one line (exit 2 from the CLI); finding
// the grids when opening a file reads little of it.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "accel/brick_order.h"
#include "io/vdb_grid.h"
#include "io/vdb_validate.h"
#include "io/vdb_volume.h"
#include "support/test_support.h"
#include "support/volume_samples.h"

namespace eg::test {
namespace {

// A uint8 ball of radius 20 around (40, 40, 40) in 112 x 96 x 96 samples, with noise so
// that the repair pass has work: tiles of 32 are 4 x 3 x 3, the x = 96.. layer and
// others far from the ball inactive.
constexpr double kIso = 100.5;
const Dims kDims{112, 96, 96};

std::string ball_bytes() {
  std::string bytes(std::size_t(kDims[0] * kDims[1] * kDims[2]), '\0');
  std::size_t i = 0;
  for (std::int64_t z = 0; z < kDims[2]; ++z)
    for (std::int64_t y = 0; y < kDims[1]; ++y)
      for (std::int64_t x = 0; x < kDims[0]; ++x, ++i) {
        const double r = std::sqrt(double((x - 40) * (x - 40) + (y - 40) * (y - 40) + (z - 40) * (z - 40)));
        const double noise = double((x * 7 + y * 13 + z * 29) % 11) - 5.0;
        bytes[i] = char(std::uint8_t(std::clamp(100.0 + 12.0 * (20.0 - r) + noise, 0.0, 255.0)));
      }
  return bytes;
}

struct Files {
  TempDir dir;
  std::string bytes = ball_bytes();
  std::string raw = dir.file("b_112x96x96_uint8.raw");
  std::string vdb = dir.file("b.vdb");
  io::VdbWriteOptions options;
  Files() {
    write_file(raw, bytes);
    options.brick = 16;
    options.tile = 32;
    io::convert_to_vdb(raw, {}, vdb, options);
  }
};

// The bytes of each grid of a .vdb as the tiled source counts them (grid start to end).
std::vector<std::uint64_t> grid_bytes(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  EXPECT_GE(fd, 0);
  const io::vdb::FileByteReader reader(fd, std::int64_t(read_file(path).size()), path);
  const io::vdb::FileLayout layout = io::vdb::check_file(path, reader);
  ::close(fd);
  std::vector<std::uint64_t> bytes;
  for (const auto& g : layout.grids) bytes.push_back(std::uint64_t(g.end_pos - g.grid_pos));
  return bytes;
}

// A ByteReader over another that counts the bytes it read.
class CountingReader final : public io::vdb::ByteReader {
 public:
  explicit CountingReader(const io::vdb::ByteReader& inner) : inner_(inner) {}
  std::size_t read(std::int64_t at, char* dst, std::size_t n) const override {
    const std::size_t got = inner_.read(at, dst, n);
    bytes += got;
    return got;
  }
  std::int64_t size() const override { return inner_.size(); }
  mutable std::size_t bytes = 0;

 private:
  const io::vdb::ByteReader& inner_;
};

// The file's grids, whole, in file order (tiles x fastest).
openvdb::GridPtrVec file_grids(const std::string& path, const Dims& tiles) {
  openvdb::io::File file(path);
  file.open();
  openvdb::GridPtrVec grids;
  for (std::int64_t k = 0; k < tiles[2]; ++k)
    for (std::int64_t j = 0; j < tiles[1]; ++j)
      for (std::int64_t i = 0; i < tiles[0]; ++i)
        grids.push_back(file.readGrid(io::vdb::tile_grid_name(tiles[0] * tiles[1] * tiles[2], i, j, k)));
  file.close();
  return grids;
}

const Dims kTiles{4, 3, 3};

// The same volume as `edgegroups brick` wrote it before format 3: tile t holds samples
// [32 t, 32 t + 32] (clipped), at grid index = sample index, format 2, no apron keys;
// every other key as the format-3 file has it.
std::string format2_copy(const Files& f) {
  const openvdb::GridPtrVec now = file_grids(f.vdb, kTiles);
  openvdb::GridPtrVec grids;
  std::size_t g = 0;
  for (std::int64_t k = 0; k < kTiles[2]; ++k)
    for (std::int64_t j = 0; j < kTiles[1]; ++j)
      for (std::int64_t i = 0; i < kTiles[0]; ++i, ++g) {
        const Dims t{i, j, k};
        Dims lo{}, hi{};
        for (int a = 0; a < 3; ++a) {
          lo[a] = 32 * t[a];
          hi[a] = std::min(lo[a] + 32, kDims[a] - 1);
        }
        auto grid = openvdb::FloatGrid::create(0.0f);
        auto acc = grid->getAccessor();
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
          for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
            for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
              acc.setValue(openvdb::Coord(int(x), int(y), int(z)),
                           float(std::uint8_t(f.bytes[std::size_t((z * kDims[1] + y) * kDims[0] + x)])));
        for (auto m = now[g]->beginMeta(); m != now[g]->endMeta(); ++m)
          if (m->first.rfind("edgegroups_", 0) == 0) grid->insertMeta(m->first, *m->second);
        grid->removeMeta(io::vdb::kApronBelowKey);
        grid->removeMeta(io::vdb::kApronAboveKey);
        grid->insertMeta(io::vdb::kFormatKey, openvdb::Int32Metadata(2));
        grid->insertMeta(io::vdb::kBoxMinKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(lo[0]), int(lo[1]), int(lo[2]))));
        grid->insertMeta(io::vdb::kBoxMaxKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(hi[0]), int(hi[1]), int(hi[2]))));
        grid->setName(now[g]->getName());
        grids.push_back(grid);
      }
  const std::string path = f.dir.file("format2.vdb");
  openvdb::io::File(path).write(grids);
  return path;
}

// The tiles (file order) holding at least one brick active at kIso.
std::vector<bool> active_tiles(const VolumeSource& source, std::int64_t brick) {
  const BrickGrid grid(kDims, brick);
  std::vector<bool> active(std::size_t(kTiles[0] * kTiles[1] * kTiles[2]), false);
  for (std::uint32_t b : ordered_active_bricks(grid, *source.stored_ranges(brick), kIso, BrickOrder::Morton)) {
    const BrickBox box = grid.box(b);
    active[std::size_t((box.lo[2] / 32 * kTiles[1] + box.lo[1] / 32) * kTiles[0] + box.lo[0] / 32)] = true;
  }
  return active;
}

TEST(VdbApron, TheWriterHoldsTheWidestHaloAroundEachTile) {
  const io::vdb::Apron apron = io::vdb::widest_apron();
  EXPECT_EQ(apron.below, 1);  // the central differences of normals and Macet
  EXPECT_EQ(apron.above, 2);  // those, past the sample after a brick's last cell
  Files f;
  const openvdb::GridPtrVec grids = file_grids(f.vdb, kTiles);
  EXPECT_EQ(grids[0]->metaValue<int>(io::vdb::kFormatKey), 3);
  EXPECT_EQ(grids[0]->metaValue<int>(io::vdb::kApronBelowKey), 1);
  EXPECT_EQ(grids[0]->metaValue<int>(io::vdb::kApronAboveKey), 2);
  // Tile (1, 1, 1) holds samples [31, 65] on each axis, at grid indices one higher (its
  // box starts on a leaf); tile (3, 2, 2), the last, [95, 111] x [63, 95] x [63, 95].
  const openvdb::GridBase& middle = *grids[std::size_t((1 * kTiles[1] + 1) * kTiles[0] + 1)];
  EXPECT_EQ(middle.metaValue<openvdb::Vec3i>(io::vdb::kBoxMinKey), openvdb::Vec3i(31, 31, 31));
  EXPECT_EQ(middle.metaValue<openvdb::Vec3i>(io::vdb::kBoxMaxKey), openvdb::Vec3i(65, 65, 65));
  EXPECT_EQ(middle.evalActiveVoxelBoundingBox(), openvdb::CoordBBox({32, 32, 32}, {66, 66, 66}));
  EXPECT_EQ(grids.back()->evalActiveVoxelBoundingBox(), openvdb::CoordBBox({96, 64, 64}, {112, 96, 96}));
  // World positions are the samples': index (32, 32, 32) is sample (31, 31, 31).
  const openvdb::Vec3d w = middle.indexToWorld(openvdb::Vec3d(32, 32, 32));
  EXPECT_EQ(w, openvdb::Vec3d(31, 31, 31));
}

TEST(VdbApron, ADefaultModeExtractionReadsEachActiveTileOnce) {
  Files f;
  const std::vector<std::uint64_t> sizes = grid_bytes(f.vdb);
  ASSERT_EQ(sizes.size(), 36u);
  const auto source = open_volume_source(f.vdb);  // the default cache holds every tile
  const std::vector<bool> active = active_tiles(*source, 16);
  std::uint64_t expected = 0;
  std::size_t count = 0;
  for (std::size_t t = 0; t < active.size(); ++t)
    if (active[t]) expected += sizes[t], ++count;
  EXPECT_GT(count, 4u);
  EXPECT_LT(count, 36u);  // some tiles are not read at all
  BrickOptions bricks;
  bricks.brick = 16;
  BrickStats stats;
  ExtractReport report;
  const ExtractOptions options{kIso};  // the default mode: Macet warp, repair
  const Mesh from_vdb = extract_bricked(*source, options, bricks, &stats, &report);
  EXPECT_GT(from_vdb.triangle_count(), 1000u);
  EXPECT_GT(report.stats.repair.vertices_changed, 0u);  // the pass read its field too
  EXPECT_EQ(stats.file_bytes_read, expected);
  // The same mesh as from the raw file and from the format-2 file, which reads tiles
  // more than once: its bricks' halos reach into neighbouring tiles.
  const Mesh from_raw = extract_bricked(*open_volume_source(f.raw), options, bricks);
  EXPECT_TRUE(identical(from_vdb, from_raw));
  const std::string old = format2_copy(f);
  const auto old_source = open_volume_source(old);
  BrickStats old_stats;
  const Mesh from_old = extract_bricked(*old_source, options, bricks, &old_stats);
  EXPECT_TRUE(identical(from_vdb, from_old));
  std::uint64_t old_active = 0;
  const std::vector<std::uint64_t> old_sizes = grid_bytes(old);
  for (std::size_t t = 0; t < active.size(); ++t)
    if (active[t]) old_active += old_sizes[t];
  EXPECT_GT(old_stats.file_bytes_read, old_active);
  // Plain Marching Cubes reads the active tiles once too.
  const auto plain_source = open_volume_source(f.vdb);
  BrickStats plain_stats;
  extract_bricked(*plain_source, ExtractOptions::plain(kIso), bricks, &plain_stats);
  EXPECT_EQ(plain_stats.file_bytes_read, expected);
}

// Opening a converted file finds the grid descriptors, one before each grid, with small
// reads: a 1 MiB buffer read the whole file (from the disk, with a cold page cache)
// before the first tile.
TEST(VdbApron, FindingTheGridsReadsLittleOfTheFile) {
  Files f;
  const std::int64_t size = std::int64_t(read_file(f.vdb).size());
  const int fd = ::open(f.vdb.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  const io::vdb::FileByteReader file(fd, size, f.vdb);
  const CountingReader counting(file);
  const io::vdb::FileLayout layout = io::vdb::check_file(f.vdb, counting);
  ::close(fd);
  EXPECT_EQ(layout.grids.size(), 36u);
  EXPECT_LE(counting.bytes, std::size_t(37 * 4096));  // the header's, then one small read per grid
  EXPECT_LT(std::int64_t(counting.bytes) * 4, size);
}

TEST(VdbApron, ABoxInsideOneTilesHeldSamplesReadsThatTileOnly) {
  Files f;
  const std::vector<std::uint64_t> sizes = grid_bytes(f.vdb);
  // Per axis: tile 1 holds [31, 65]; tile 0 holds [0, 33]; the last tile on x [95, 111].
  const struct {
    Dims lo, hi;
    std::size_t tile;
  } cases[] = {
      {{31, 31, 31}, {65, 65, 65}, std::size_t((1 * 3 + 1) * 4 + 1)},  // a brick of 32 with the widest halo
      {{0, 0, 0}, {33, 33, 33}, 0},
      {{95, 63, 31}, {111, 95, 49}, std::size_t((1 * 3 + 2) * 4 + 3)},
      {{40, 31, 64}, {41, 32, 65}, std::size_t((2 * 3 + 1) * 4 + 1)},  // fits tiles 1 and 2 in z: the later one
  };
  for (const auto& c : cases) {
    const auto source = open_volume_source(f.vdb);
    Buffer<unsigned char> out;
    source->read_box(c.lo, c.hi, out);
    EXPECT_TRUE(as_string(out) == box_of(f.bytes, kDims, VoxelType::UInt8, c.lo, c.hi));
    EXPECT_EQ(source->file_bytes_read(), sizes[c.tile]) << "box from " << c.lo[0] << "," << c.lo[1] << "," << c.lo[2];
  }
  // One sample more on any side needs a second tile on that axis.
  const auto source = open_volume_source(f.vdb);
  Buffer<unsigned char> out;
  source->read_box({30, 31, 31}, {65, 65, 65}, out);
  EXPECT_EQ(source->file_bytes_read(), sizes[std::size_t((1 * 3 + 1) * 4 + 1)] + sizes[std::size_t((1 * 3 + 1) * 4 + 0)]);
}

// Every box with corners within 3 samples of a tile corner, of several sizes, read
// through a cache of one tile, byte for byte: from the format-3 and the format-2 file.
TEST(VdbApron, BoxesCrossingTileCornersReadExactlyFromEitherFormat) {
  Files f;
  const std::string old = format2_copy(f);
  for (const std::string& path : {f.vdb, old}) {
    SCOPED_TRACE(path);
    ReadOptions tiny;
    tiny.cache_bytes = 1;
    const auto source = open_volume_source(path, tiny);
    Buffer<unsigned char> out;
    int boxes = 0;
    for (std::int64_t c : {32, 64})
      for (std::int64_t from = c - 3; from <= c + 1; ++from)
        for (std::int64_t size : {1, 2, 3, 5, 37}) {
          const Dims lo{from, from - 1, from + 1};
          Dims hi{};
          for (int a = 0; a < 3; ++a) hi[a] = std::min(kDims[a] - 1, lo[a] + size - 1);
          source->read_box(lo, hi, out);
          ASSERT_TRUE(as_string(out) == box_of(f.bytes, kDims, VoxelType::UInt8, lo, hi))
              << lo[0] << "," << lo[1] << "," << lo[2] << " + " << size;
          ++boxes;
        }
    EXPECT_EQ(boxes, 50);
    expect_boxes_match(*source, f.bytes, 40);
  }
}

// A format-3 file with its first grid's apron keys changed: refused with one line, at
// open or at the first read, and by the CLI with exit 2 and no output.
TEST(VdbApron, HostileApronMetadataIsRefused) {
  openvdb::initialize();
  Files f;
  const auto rewrite = [&](const std::string& name, auto&& change) {
    openvdb::GridPtrVec grids = file_grids(f.vdb, kTiles);
    change(*grids[0]);
    openvdb::io::File(f.dir.file(name)).write(grids);
    return f.dir.file(name);
  };
  const std::map<std::string, std::string> expected = {
      {"negative.vdb", "bad apron width -1 for tiles of 32"},
      {"huge.vdb", "bad apron width 2147483647 for tiles of 32"},
      {"missing.vdb", "missing edgegroups_apron_below or edgegroups_apron_above"},
      {"narrower.vdb", "does not hold the box of its tile"},
      {"wider.vdb", "does not hold the box of its tile"},
  };
  rewrite("negative.vdb", [](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronBelowKey, openvdb::Int32Metadata(-1)); });
  rewrite("huge.vdb", [](openvdb::GridBase& g) {
    g.insertMeta(io::vdb::kApronAboveKey, openvdb::Int32Metadata(std::numeric_limits<int>::max()));
  });
  rewrite("missing.vdb", [](openvdb::GridBase& g) { g.removeMeta(io::vdb::kApronAboveKey); });
  rewrite("narrower.vdb", [](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronAboveKey, openvdb::Int32Metadata(1)); });
  rewrite("wider.vdb", [](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronBelowKey, openvdb::Int32Metadata(5)); });
  for (const auto& [name, part] : expected) {
    SCOPED_TRACE(name);
    try {
      const auto source = open_volume_source(f.dir.file(name));
      Buffer<unsigned char> out;
      source->read_box({0, 0, 0}, {kDims[0] - 1, kDims[1] - 1, kDims[2] - 1}, out);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
    const CliResult r = run_cli("extract " + f.dir.file(name) + " -o " + f.dir.file("m.ply") + " --iso 100.5 -q");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(file_exists(f.dir.file("m.ply")));
  }
}

}  // namespace
}  // namespace eg::test
