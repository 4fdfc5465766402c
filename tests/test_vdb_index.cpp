// The grid index of a converted .vdb (io/vdb_index.h): `edgegroups brick` writes it, and
// opening the file takes the grids from it with a few reads instead of one per grid; the
// grids it gives are those the descriptor walk finds; extraction gives the same mesh with
// and without it; OpenVDB still reads the file; a corrupt index (a wrong position, tile
// or grid count, length, a truncated file, an entry that disagrees with its grid's own
// descriptor) is refused with one line (exit 2 from the CLI).
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>

#include "io/vdb_grid.h"
#include "io/vdb_index.h"
#include "io/vdb_validate.h"
#include "io/vdb_volume.h"
#include "support/refusal.h"
#include "support/test_support.h"

namespace eg::test {
namespace {

// A uint8 ball of radius 20 around (40, 40, 40) in 112 x 96 x 96 samples: tiles of 32
// are 4 x 3 x 3 = 36 grids, some inactive at kIso.
constexpr double kIso = 100.5;
const Dims kDims{112, 96, 96};
constexpr std::int64_t kGrids = 36;

std::string ball_bytes() {
  return test::ball_bytes(kDims, [](std::int64_t x, std::int64_t y, std::int64_t /*z*/) { return double((x * 7 + y * 13) % 5); });
}

struct Files {
  TempDir dir;
  std::string bytes = ball_bytes();
  std::string raw = dir.file("b_112x96x96_uint8.raw");
  std::string vdb = dir.file("b.vdb");          // with the index
  std::string bare = dir.file("bare.vdb");      // brick --no-index
  Files() {
    write_file(raw, bytes);
    io::VdbWriteOptions options;
    options.brick = 16;
    options.tile = 32;
    io::convert_to_vdb(raw, {}, vdb, options);
    options.index = false;
    io::convert_to_vdb(raw, {}, bare, options);
  }
};

// The file's layout as check_file finds it, and the bytes it read doing so.
struct Checked {
  io::vdb::FileLayout layout;
  std::size_t reads = 0, bytes = 0;
};

class CountingReader final : public io::vdb::ByteReader {
 public:
  explicit CountingReader(const io::vdb::ByteReader& inner) : inner_(inner) {}
  std::size_t read(std::int64_t at, char* dst, std::size_t n) const override {
    ++reads;
    const std::size_t got = inner_.read(at, dst, n);
    bytes += got;
    return got;
  }
  std::int64_t size() const override { return inner_.size(); }
  mutable std::size_t reads = 0, bytes = 0;

 private:
  const io::vdb::ByteReader& inner_;
};

Checked check(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  EXPECT_GE(fd, 0);
  const io::vdb::FileByteReader file(fd, std::int64_t(read_file(path).size()), path);
  const CountingReader counting(file);
  Checked c;
  c.layout = io::vdb::check_file(path, counting);
  ::close(fd);
  c.reads = counting.reads;
  c.bytes = counting.bytes;
  return c;
}

// Where the index's characters start in `bytes` (a file holding one).
std::size_t index_at(const std::string& bytes) {
  const std::size_t at = bytes.find("EGINDEX1");
  EXPECT_NE(at, std::string::npos);
  return at;
}

// A copy of `from` whose index key is renamed (same length): the same bytes, positions
// included, read through the descriptor walk.
std::string unindexed_copy(const Files& f, const std::string& name) {
  std::string bytes = read_file(f.vdb);
  const std::size_t key = bytes.find(io::vdb::kIndexKey);
  EXPECT_NE(key, std::string::npos);
  bytes[key + std::string(io::vdb::kIndexKey).size() - 1] = 'y';  // "edgegroups_indey"
  write_file(f.dir.file(name), bytes);
  return f.dir.file(name);
}

// Entry `g`'s position `which` (0 grid, 1 block, 2 end) as the index text holds it: 12
// hex digits at this offset of the file.
std::size_t position_at(const std::string& bytes, std::int64_t g, int which) {
  return index_at(bytes) + 40 + std::size_t(g) * 36 + std::size_t(which) * 12;
}

std::string hex12(std::int64_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "%012llx", static_cast<unsigned long long>(v));
  return text;
}

// Every sample of the file, as the tiled source reads it.
Buffer<unsigned char> all_samples(const std::string& path) {
  const auto source = open_volume_source(path);
  Buffer<unsigned char> out;
  source->read_box({0, 0, 0}, {kDims[0] - 1, kDims[1] - 1, kDims[2] - 1}, out);
  return out;
}

TEST(VdbIndex, BrickWritesTheIndexAndOpeningReadsOnlyTheStartOfTheFile) {
  Files f;
  openvdb::initialize();
  openvdb::io::File file(f.vdb);
  file.open();
  const openvdb::MetaMap::Ptr meta = file.getMetadata();
  file.close();
  const auto text = meta->getMetadata<openvdb::StringMetadata>(io::vdb::kIndexKey);
  ASSERT_TRUE(text);
  EXPECT_EQ(text->value().size(), io::vdb::index_chars(kGrids));
  EXPECT_EQ(text->value().substr(0, 40), "EGINDEX1" "00000004" "00000003" "00000003" "00000024");
  const Checked indexed = check(f.vdb);
  EXPECT_TRUE(indexed.layout.indexed);
  ASSERT_EQ(indexed.layout.grids.size(), std::size_t(kGrids));
  // The header, the index and the first descriptor: all in the file's first 4 KiB here,
  // where the walk reads one 4 KiB block per grid.
  EXPECT_LE(indexed.reads, 2u);
  EXPECT_LE(indexed.bytes, std::size_t(2 * 4096));
  const Checked walked = check(unindexed_copy(f, "walked.vdb"));
  EXPECT_FALSE(walked.layout.indexed);
  EXPECT_GE(walked.reads, std::size_t(kGrids));
  ASSERT_EQ(walked.layout.grids.size(), indexed.layout.grids.size());
  for (std::size_t g = 0; g < walked.layout.grids.size(); ++g) {
    const io::vdb::GridEntry &a = indexed.layout.grids[g], &b = walked.layout.grids[g];
    EXPECT_EQ(a.unique_name, b.unique_name);
    EXPECT_EQ(a.type, b.type);
    EXPECT_EQ(a.half, b.half);
    EXPECT_EQ(a.instance_parent, b.instance_parent);
    EXPECT_EQ(a.header_pos, b.header_pos);
    EXPECT_EQ(a.grid_pos, b.grid_pos);
    EXPECT_EQ(a.block_pos, b.block_pos);
    EXPECT_EQ(a.end_pos, b.end_pos);
  }
  EXPECT_FALSE(check(f.bare).layout.indexed);
  // The index costs its 40 + 36 characters per grid and the metadata entry's framing.
  EXPECT_EQ(read_file(f.vdb).size() - read_file(f.bare).size(),
            io::vdb::index_chars(kGrids) + 4 + std::string(io::vdb::kIndexKey).size() + 4 + 6 + 4);
}

TEST(VdbIndex, ExtractionIsTheSameWithAndWithoutTheIndex) {
  Files f;
  const std::string walked = unindexed_copy(f, "walked.vdb");
  const Buffer<unsigned char> samples = all_samples(f.vdb);
  ASSERT_EQ(samples.size(), f.bytes.size());
  EXPECT_EQ(std::memcmp(f.bytes.data(), samples.data(), samples.size()), 0);
  for (const std::string mode : {"", " --plain"}) {
    SCOPED_TRACE(mode);
    std::string first;
    for (const std::string& path : {f.vdb, walked, f.bare}) {
      const std::string mesh = f.dir.file("m.ply");
      const CliResult r = run_cli("extract " + path + " -o " + mesh + " --iso 100.5 --memory-limit 64M -q" + mode);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      const std::string bytes = read_file(mesh);
      EXPECT_GT(bytes.size(), 10000u);
      if (first.empty()) first = bytes;
      EXPECT_EQ(bytes, first) << path;
    }
  }
}

TEST(VdbIndex, OpenVdbStillReadsTheFile) {
  Files f;
  openvdb::initialize();
  openvdb::io::File file(f.vdb);
  file.open();
  openvdb::GridPtrVec grids = *file.readAllGridMetadata();
  EXPECT_EQ(grids.size(), std::size_t(kGrids));
  // Tile (1, 2, 0) holds samples x 32..63, y 64..95, z 0..31 in its tree.
  const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(io::vdb::tile_grid_name(kGrids, 1, 2, 0)));
  file.close();
  ASSERT_TRUE(grid);
  const auto acc = grid->getConstAccessor();
  for (const auto& [x, y, z] : {std::array<int, 3>{32, 64, 0}, {63, 95, 31}, {40, 70, 20}})
    EXPECT_EQ(acc.getValue(openvdb::Coord(x, y, z)),
              float(std::uint8_t(f.bytes[std::size_t((z * kDims[1] + y) * kDims[0] + x)])));
}

// A corrupt index is refused, with one line: at open for what the index says of itself
// and of the file, when the grid is read for an entry its grid's descriptor contradicts.
TEST(VdbIndex, ACorruptIndexIsRefusedWithOneLine) {
  Files f;
  const std::string good = read_file(f.vdb);
  const Checked layout = check(f.vdb);
  const auto& grids = layout.layout.grids;
  const auto corrupt = [&](const std::string& name, const std::function<void(std::string&)>& change) {
    std::string bytes = good;
    change(bytes);
    write_file(f.dir.file(name), bytes);
  };
  const auto patch = [&](std::size_t at, const std::string& text) {
    return [at, text](std::string& bytes) { bytes.replace(at, text.size(), text); };
  };
  const std::int64_t g = 5;
  // A grid position moved by 8 (inside the file): its descriptor is no longer right before it.
  corrupt("grid_pos.vdb", patch(position_at(good, g, 0), hex12(grids[g].grid_pos + 8)));
  // A block position moved, consistent with the other entries: caught when the grid is read.
  corrupt("block_pos.vdb", patch(position_at(good, g, 1), hex12(grids[g].block_pos + 1)));
  // The last end position past the end of the file.
  corrupt("end_pos.vdb", patch(position_at(good, kGrids - 1, 2), hex12(std::int64_t(good.size()) + 1)));
  // Positions out of order: a block position before its grid's start.
  corrupt("order.vdb", patch(position_at(good, g, 1), hex12(grids[g].grid_pos - 1)));
  // Tile counts whose product is still 36 but not the file's tiles (names differ).
  corrupt("tiles.vdb", patch(index_at(good) + 8, "00000003" "00000004"));
  // A grid count other than the file's.
  corrupt("count.vdb", patch(index_at(good) + 32, "00000023"));
  // A character that is not a hex digit.
  corrupt("digit.vdb", patch(position_at(good, g, 2) + 3, "g"));
  // The file cut inside its last grid (whose tree holds no leaf: its block and end positions are the same).
  ASSERT_GT(grids.back().end_pos - grids.back().grid_pos, 100);
  corrupt("truncated.vdb", [&](std::string& bytes) { bytes.resize(bytes.size() - 100); });
  // An index shorter than its grids need (OpenVDB writes the file with that metadata).
  {
    openvdb::initialize();
    openvdb::io::File in(f.vdb);
    in.open();
    openvdb::GridPtrVecPtr all = in.getGrids();
    openvdb::MetaMap meta = *in.getMetadata();
    in.close();
    meta.insertMeta(io::vdb::kIndexKey, openvdb::StringMetadata(
                                            meta.metaValue<std::string>(io::vdb::kIndexKey).substr(0, 40 + 36 * 35)));
    openvdb::io::File(f.dir.file("short.vdb")).write(*all, meta);
  }
  const std::map<std::string, std::string> expected = {
      {"grid_pos.vdb", "grid 5 ('density_1_1_0') does not start right after its descriptor"},
      {"block_pos.vdb", "grid 'density_1_1_0': its descriptor (at byte"},
      {"end_pos.vdb", "past the end of the file"},
      {"order.vdb", "out of order"},
      {"tiles.vdb", "not the grid of tile"},
      {"count.vdb", "its tile and grid counts disagree with the file's 36 grids"},
      {"digit.vdb", "a character that is not a hex digit"},
      {"truncated.vdb", "past the end of the file"},
      {"short.vdb", "1300 characters, not EGINDEX1 and the 1336 of the file's 36 grids"},
  };
  for (const auto& [name, part] : expected) {
    SCOPED_TRACE(name);
    expect_refused([&] { all_samples(f.dir.file(name)); }, part);
    // The CLI reads all tiles of a low isovalue (every brick active).
    expect_cli_refuses("extract " + f.dir.file(name) + " -o " + f.dir.file("m.ply") + " --iso 0.5 -q --memory-limit 64M",
                       f.dir.file("m.ply"), part);
  }
}

}  // namespace
}  // namespace eg::test
