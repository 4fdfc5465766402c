// The apron of a converted .vdb (format 4, io/vdb_volume.h): each tile grid holds the
// samples a brick inside it reads with the widest halo (vdb::widest_apron), its own in
// the tree and the apron beside it (io/vdb_apron.h), so a default-mode extraction out of
// core reads each active tile once and no other; a box that fits in one tile's held
// samples reads that one tile, and boxes crossing tile corners are exact; every mode
// gives the raw file's mesh; the aprons cost at most 15 % over the tiles alone; files of
// format 3 (the apron in the tree) and 2 (one sample above, none below) still read the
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
#include "io/vdb_apron.h"
#include "io/vdb_grid.h"
#include "io/vdb_validate.h"
#include "io/vdb_volume.h"
#include "support/refusal.h"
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
  return test::ball_bytes(kDims, [](std::int64_t x, std::int64_t y, std::int64_t z) { return double((x * 7 + y * 13 + z * 29) % 11) - 5.0; });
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

// The same volume as `edgegroups brick` wrote it in an older format, every other key as
// the format-4 file has it. Format 3: tile t holds samples [32 t - 1, 32 t + 33]
// (clipped) in its tree, at grid index = sample index + 1, with the apron keys (1, 2).
// Format 2: [32 t, 32 t + 32] at grid index = sample index, no apron keys.
std::string old_format_copy(const Files& f, int format) {
  const openvdb::GridPtrVec now = file_grids(f.vdb, kTiles);
  const int below = format == 3 ? 1 : 0, above = format == 3 ? 2 : 1;
  openvdb::GridPtrVec grids;
  std::size_t g = 0;
  for (std::int64_t k = 0; k < kTiles[2]; ++k)
    for (std::int64_t j = 0; j < kTiles[1]; ++j)
      for (std::int64_t i = 0; i < kTiles[0]; ++i, ++g) {
        const Dims t{i, j, k};
        Dims lo{}, hi{};
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::max<std::int64_t>(0, 32 * t[a] - below);
          hi[a] = std::min(32 * t[a] + 31 + above, kDims[a] - 1);
        }
        auto grid = openvdb::FloatGrid::create(0.0f);
        auto acc = grid->getAccessor();
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
          for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
            for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
              acc.setValue(openvdb::Coord(int(x + below), int(y + below), int(z + below)),
                           float(std::uint8_t(f.bytes[std::size_t((z * kDims[1] + y) * kDims[0] + x)])));
        for (auto m = now[g]->beginMeta(); m != now[g]->endMeta(); ++m)
          if (m->first.rfind("edgegroups_", 0) == 0 && m->first != io::vdb::kApronKey) grid->insertMeta(m->first, *m->second);
        if (format == 2) {
          grid->removeMeta(io::vdb::kApronBelowKey);
          grid->removeMeta(io::vdb::kApronAboveKey);
        }
        grid->insertMeta(io::vdb::kFormatKey, openvdb::Int32Metadata(format));
        grid->insertMeta(io::vdb::kBoxMinKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(lo[0]), int(lo[1]), int(lo[2]))));
        grid->insertMeta(io::vdb::kBoxMaxKey, openvdb::Vec3IMetadata(openvdb::Vec3i(int(hi[0]), int(hi[1]), int(hi[2]))));
        grid->setName(now[g]->getName());
        grids.push_back(grid);
      }
  const std::string path = f.dir.file("format" + std::to_string(format) + ".vdb");
  openvdb::io::File(path).write(grids);
  return path;
}

// The file's bytes the tiles (file order) flagged in `tiles` span.
std::uint64_t bytes_of(const std::string& path, const std::vector<bool>& tiles) {
  const std::vector<std::uint64_t> sizes = grid_bytes(path);
  std::uint64_t n = 0;
  for (std::size_t t = 0; t < tiles.size(); ++t)
    if (tiles[t]) n += sizes[t];
  return n;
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
  EXPECT_EQ(grids[0]->metaValue<int>(io::vdb::kFormatKey), 4);
  EXPECT_EQ(grids[0]->metaValue<int>(io::vdb::kApronBelowKey), 1);
  EXPECT_EQ(grids[0]->metaValue<int>(io::vdb::kApronAboveKey), 2);
  // Tile (1, 1, 1) holds samples [31, 65] on each axis, [32, 63] of them in its tree at
  // grid index = sample index, 4^3 leaves; tile (3, 2, 2), the last, [95, 111] x [63, 95]
  // x [63, 95], of which [96, 111] x [64, 95] x [64, 95] in the tree.
  const openvdb::GridBase& middle = *grids[std::size_t((1 * kTiles[1] + 1) * kTiles[0] + 1)];
  EXPECT_EQ(middle.metaValue<openvdb::Vec3i>(io::vdb::kBoxMinKey), openvdb::Vec3i(31, 31, 31));
  EXPECT_EQ(middle.metaValue<openvdb::Vec3i>(io::vdb::kBoxMaxKey), openvdb::Vec3i(65, 65, 65));
  EXPECT_EQ(middle.evalActiveVoxelBoundingBox(), openvdb::CoordBBox({32, 32, 32}, {63, 63, 63}));
  EXPECT_EQ(static_cast<const openvdb::FloatGrid&>(middle).tree().leafCount(), 64u);
  EXPECT_EQ(grids.back()->evalActiveVoxelBoundingBox(), openvdb::CoordBBox({96, 64, 64}, {111, 95, 95}));
  // The apron beside the tree: the samples of [31, 65]^3 outside [32, 63]^3, as bytes.
  const std::string stored = middle.metaValue<std::string>(io::vdb::kApronKey);
  const std::size_t n = 35 * 35 * 35 - 32 * 32 * 32;
  std::string decoded(n, '\0');
  EXPECT_FALSE(io::vdb::decode_apron(stored, reinterpret_cast<unsigned char*>(decoded.data()), n));
  EXPECT_EQ(decoded.substr(0, 35), box_of(f.bytes, kDims, VoxelType::UInt8, {31, 31, 31}, {65, 31, 31}));  // the first row
  EXPECT_EQ(decoded.substr(n - 35), box_of(f.bytes, kDims, VoxelType::UInt8, {31, 65, 65}, {65, 65, 65}));  // the last
  // World positions are the samples'.
  const openvdb::Vec3d w = middle.indexToWorld(openvdb::Vec3d(32, 32, 32));
  EXPECT_EQ(w, openvdb::Vec3d(32, 32, 32));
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
  const std::string old = old_format_copy(f, 2);
  const auto old_source = open_volume_source(old);
  BrickStats old_stats;
  const Mesh from_old = extract_bricked(*old_source, options, bricks, &old_stats);
  EXPECT_TRUE(identical(from_vdb, from_old));
  EXPECT_GT(old_stats.file_bytes_read, bytes_of(old, active));
  // Format 3, the apron in the tree, reads each active tile once too.
  const std::string format3 = old_format_copy(f, 3);
  BrickStats format3_stats;
  const Mesh from_format3 = extract_bricked(*open_volume_source(format3), options, bricks, &format3_stats);
  EXPECT_TRUE(identical(from_vdb, from_format3));
  EXPECT_EQ(format3_stats.file_bytes_read, bytes_of(format3, active));
  // Plain Marching Cubes reads the active tiles once too.
  const auto plain_source = open_volume_source(f.vdb);
  BrickStats plain_stats;
  extract_bricked(*plain_source, ExtractOptions::plain(kIso), bricks, &plain_stats);
  EXPECT_EQ(plain_stats.file_bytes_read, expected);
}

// Every mode out of core gives, from the format-4 file, the mesh it gives from the raw
// file (and the format-3 file, the apron in its trees), byte for byte.
TEST(VdbApron, EveryModeGivesTheRawFilesMesh) {
  Files f;
  const std::string format3 = old_format_copy(f, 3);
  ExtractOptions normals{kIso};
  normals.normals = true;
  ExtractOptions projection{kIso};
  projection.macet = Macet::Projection;
  projection.repair = false;
  const std::pair<const char*, ExtractOptions> modes[] = {
      {"default", ExtractOptions{kIso}}, {"plain", ExtractOptions::plain(kIso)}, {"normals", normals},
      {"projection", projection}};
  BrickOptions bricks;
  bricks.brick = 16;
  for (const auto& [name, options] : modes) {
    SCOPED_TRACE(name);
    const Mesh from_raw = extract_bricked(*open_volume_source(f.raw), options, bricks);
    EXPECT_GT(from_raw.triangle_count(), 1000u);
    EXPECT_TRUE(identical(extract_bricked(*open_volume_source(f.vdb), options, bricks), from_raw));
    EXPECT_TRUE(identical(extract_bricked(*open_volume_source(format3), options, bricks), from_raw));
  }
}

// Sums of Gaussian blobs (as bench/gen_gaussian_volume makes them) as uint8, n^3.
std::string blobs_bytes(std::int64_t n) {
  const double c[4][3] = {{0.3, 0.4, 0.5}, {0.7, 0.6, 0.3}, {0.5, 0.2, 0.7}, {0.2, 0.8, 0.8}};
  std::string bytes(std::size_t(n * n * n), '\0');
  std::size_t i = 0;
  for (std::int64_t z = 0; z < n; ++z)
    for (std::int64_t y = 0; y < n; ++y)
      for (std::int64_t x = 0; x < n; ++x, ++i) {
        double v = 0;
        for (const auto& b : c) {
          const double dx = double(x) / double(n) - b[0], dy = double(y) / double(n) - b[1], dz = double(z) / double(n) - b[2];
          v += std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * 0.12 * 0.12));
        }
        bytes[i] = char(std::uint8_t(std::min(255.0, 200.0 * v)));
      }
  return bytes;
}

// The aprons beside the trees cost at most 15 % over the same tiles without aprons
// (issue 15 item 5); in the trees (format 3) they cost 9^3 leaves per 64^3 tile instead of
// 8^3, over a third more.
TEST(VdbApron, ApronsCostAtMostFifteenPercent) {
  TempDir dir;
  const std::int64_t n = 256;  // 4^3 tiles of 64
  const std::string raw = dir.file("g_256x256x256_uint8.raw");
  write_file(raw, blobs_bytes(n));
  for (auto compression : {io::VdbCompression::Blosc, io::VdbCompression::Zip, io::VdbCompression::None}) {
    SCOPED_TRACE(io::vdb_compression_name(compression));
    io::VdbWriteOptions options;
    options.compression = compression;
    const io::VdbWriteReport with = io::convert_to_vdb(raw, {}, dir.file("with.vdb"), options);
    options.apron = false;
    const io::VdbWriteReport without = io::convert_to_vdb(raw, {}, dir.file("without.vdb"), options);
    EXPECT_EQ(without.apron_bytes, 0);
    EXPECT_GT(with.apron_bytes, 0);
    EXPECT_EQ(with.leaves, without.leaves);  // the trees are the same
    EXPECT_LE(double(with.bytes_out), 1.15 * double(without.bytes_out));
    EXPECT_GE(with.bytes_out - without.bytes_out, with.apron_bytes);  // plus the keys' names
    EXPECT_LT(with.bytes_out - without.bytes_out, with.apron_bytes + 64 * 64);
    // Both read back the volume.
    expect_boxes_match(*open_volume_source(dir.file("with.vdb")), read_file(raw), 10);
    expect_boxes_match(*open_volume_source(dir.file("without.vdb")), read_file(raw), 10);
  }
}

// Opening a converted file without the grid index (brick --no-index, and files from
// before it) finds the grid descriptors, one before each grid, with small reads: a 1 MiB
// buffer read the whole file (from the disk, with a cold page cache) before the first
// tile. (With the index: tests/test_vdb_index.cpp.)
TEST(VdbApron, FindingTheGridsReadsLittleOfTheFile) {
  Files f;
  io::VdbWriteOptions options = f.options;
  options.index = false;
  const std::string path = f.dir.file("no_index.vdb");
  io::convert_to_vdb(f.raw, {}, path, options);
  const std::int64_t size = std::int64_t(read_file(path).size());
  const int fd = ::open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  const io::vdb::FileByteReader file(fd, size, path);
  const CountingReader counting(file);
  const io::vdb::FileLayout layout = io::vdb::check_file(path, counting);
  EXPECT_FALSE(layout.indexed);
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
// through a cache of one tile, byte for byte: from the format-4, 3 and 2 files and the
// one without aprons.
TEST(VdbApron, BoxesCrossingTileCornersReadExactlyFromEveryFormat) {
  Files f;
  io::VdbWriteOptions bare = f.options;
  bare.apron = false;
  const std::string no_apron = f.dir.file("bare.vdb");
  io::convert_to_vdb(f.raw, {}, no_apron, bare);
  for (const std::string& path : {f.vdb, old_format_copy(f, 3), old_format_copy(f, 2), no_apron}) {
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

// A format-4 file with its first grid's apron keys or apron string changed: refused with
// one line, at open or at the first read, and by the CLI with exit 2 and no output.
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
      {"no_apron.vdb", "grid 'density_0_0_0' lacks its apron (edgegroups_apron)"},
      {"apron_type.vdb", "grid 'density_0_0_0' lacks its apron (edgegroups_apron)"},
      {"apron_empty.vdb", "an empty apron"},
      {"apron_tag.vdb", "an apron of unknown encoding"},
      {"apron_short.vdb", "a Blosc apron whose header does not match"},
      {"apron_header.vdb", "a Blosc apron shorter than its header"},
      {"apron_raw.vdb", "an uncompressed apron of 3 bytes instead of "},
      {"apron_zlib.vdb", "a zlib apron that does not decode to its "},
      {"negative.vdb", "bad apron width -1 for tiles of 32"},
      {"huge.vdb", "bad apron width 2147483647 for tiles of 32"},
      {"missing.vdb", "missing edgegroups_apron_below or edgegroups_apron_above"},
      {"narrower.vdb", "does not hold the box of its tile"},
      {"wider.vdb", "does not hold the box of its tile"},
  };
  const auto apron = [](const std::string& text) {
    return [text](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronKey, openvdb::StringMetadata(text)); };
  };
  rewrite("no_apron.vdb", [](openvdb::GridBase& g) { g.removeMeta(io::vdb::kApronKey); });
  rewrite("apron_type.vdb", [](openvdb::GridBase& g) {
    g.removeMeta(io::vdb::kApronKey);
    g.insertMeta(io::vdb::kApronKey, openvdb::Int32Metadata(7));
  });
  rewrite("apron_empty.vdb", apron(""));
  rewrite("apron_tag.vdb", apron("q123"));
  rewrite("apron_raw.vdb", apron("nabc"));
  rewrite("apron_zlib.vdb", apron(std::string("z\x78\x9c\x03\x00\x00\x00\x00\x01", 9)));  // zlib of nothing
  rewrite("apron_header.vdb", apron("b0123456789"));
  {
    openvdb::GridPtrVec grids = file_grids(f.vdb, kTiles);
    std::string blosc = grids[0]->metaValue<std::string>(io::vdb::kApronKey);
    ASSERT_EQ(blosc[0], 'b');
    blosc.resize(blosc.size() - 1);  // the header's compressed size no longer matches
    apron(blosc)(*grids[0]);
    openvdb::io::File(f.dir.file("apron_short.vdb")).write(grids);
  }
  rewrite("negative.vdb", [](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronBelowKey, openvdb::Int32Metadata(-1)); });
  rewrite("huge.vdb", [](openvdb::GridBase& g) {
    g.insertMeta(io::vdb::kApronAboveKey, openvdb::Int32Metadata(std::numeric_limits<int>::max()));
  });
  rewrite("missing.vdb", [](openvdb::GridBase& g) { g.removeMeta(io::vdb::kApronAboveKey); });
  rewrite("narrower.vdb", [](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronAboveKey, openvdb::Int32Metadata(1)); });
  rewrite("wider.vdb", [](openvdb::GridBase& g) { g.insertMeta(io::vdb::kApronBelowKey, openvdb::Int32Metadata(5)); });
  for (const auto& [name, part] : expected) {
    SCOPED_TRACE(name);
    expect_refused(
        [&] {
          const auto source = open_volume_source(f.dir.file(name));
          Buffer<unsigned char> out;
          source->read_box({0, 0, 0}, {kDims[0] - 1, kDims[1] - 1, kDims[2] - 1}, out);
        },
        part);
    expect_cli_refuses("extract " + f.dir.file(name) + " -o " + f.dir.file("m.ply") + " --iso 100.5 -q",
                       f.dir.file("m.ply"), /*part=*/"");
  }
}

}  // namespace
}  // namespace eg::test
