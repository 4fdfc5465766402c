// io/vdb_tree_decode.h: the tree decoded from a grid's bytes gives, for every box, the
// values OpenVDB's own reading and copy_box give, on the grids `edgegroups brick` writes
// (every storage grid type and compression) and on grids OpenVDB writes with inactive
// values other than the background (a level set: its inactive voxels are -background
// inside, so the other mask-compression flags), internal-node tiles and root tiles; and it
// takes those grids (it does not fall back).
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <random>

#include "io/vdb_archive_reader.h"
#include "io/vdb_grid.h"
#include "io/vdb_tree_decode.h"
#include "io/vdb_volume.h"
#include "support/test_support.h"
#include "support/volume_samples.h"

namespace eg::test {
namespace {

// Grid g of `path`: the box [lo, hi] as OpenVDB reads it (copy_box) and as the decoder
// reads it, both as T.
template <class GridT, class T>
void expect_same_box(const io::vdb::ArchiveReader& reader, std::size_t g, const openvdb::Coord& lo,
                     const openvdb::Coord& hi) {
  const Dims n{hi.x() - lo.x() + 1, hi.y() - lo.y() + 1, hi.z() - lo.z() + 1};
  const std::size_t count = std::size_t(n[0] * n[1] * n[2]);
  std::vector<T> expected(count), got(count);
  const auto grid = openvdb::GridBase::grid<GridT>(reader.read_grid(g));
  io::vdb::copy_box(*grid, lo, n, expected.data(), n[0], n[0] * n[1]);
  bool decoded = false;
  reader.with_tree_bytes(g, std::nullopt, [&](const openvdb::GridBase&, std::string_view bytes, std::uint32_t compression) {
    decoded = io::vdb::TreeDecoder<typename GridT::ValueType, T>(bytes, compression, lo, hi, got.data(), n[0],
                                                                 n[0] * n[1])
                  .run();
  });
  EXPECT_TRUE(decoded) << "grid " << g;
  EXPECT_TRUE(std::memcmp(expected.data(), got.data(), count * sizeof(T)) == 0) << "grid " << g;
}

// The decoder's bit count (engine/bit_count.h) is the compiler's, on words of every density.
TEST(VdbTreeDecode, BitCountIsThePopulationCount) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 100000; ++i) {
    std::uint64_t w = rng();
    if (i % 3 == 1) w &= rng();  // sparse
    if (i % 3 == 2) w |= rng();  // dense
    ASSERT_EQ(eg::bit_count(w), __builtin_popcountll(w)) << w;
  }
  EXPECT_EQ(eg::bit_count(0), 0);
  EXPECT_EQ(eg::bit_count(~std::uint64_t(0)), 64);
}

TEST(VdbTreeDecode, TheWritersGridsDecodeAsOpenVdbReadsThem) {
  io::vdb::initialize();
  const Dims d{70, 40, 20};  // 2 x 1 x 1 tiles of 64, partial leaves on every axis
  for (VoxelType t : {VoxelType::UInt8, VoxelType::Int16, VoxelType::Float32, VoxelType::Float64, VoxelType::Int32,
                      VoxelType::UInt32})
    for (auto compression : {io::VdbCompression::Blosc, io::VdbCompression::Zip, io::VdbCompression::None}) {
      SCOPED_TRACE(std::string(voxel_type_name(t)) + " " + io::vdb_compression_name(compression));
      TempDir dir;
      std::string bytes = random_volume(d, t, 3);
      // A uniform corner, so that the trees hold 8^3 tiles too.
      const std::size_t vs = voxel_size(t);
      for (std::int64_t z = 0; z < 16; ++z)
        for (std::int64_t y = 0; y < 16; ++y)
          for (std::int64_t x = 0; x < 16; ++x)
            std::memcpy(bytes.data() + std::size_t((z * d[1] + y) * d[0] + x) * vs, bytes.data(), vs);
      const std::string raw = dir.file("v.raw");
      write_file(raw, bytes);
      io::VdbWriteOptions options;
      options.compression = compression;
      const auto report = io::convert_to_vdb(raw, {d, t, {}, {}}, dir.file("v.vdb"), options);
      EXPECT_GT(report.tiles, 0);
      const io::vdb::ArchiveReader reader(dir.file("v.vdb"));
      for (std::size_t g = 0; g < 2; ++g) {
        const openvdb::Coord lo(int(64 * g), 0, 0), hi(int(std::min<std::int64_t>(64 * g + 63, d[0] - 1)), 39, 19);
        with_voxel_type(t, [&](auto tag) {
          using T = voxel_of<decltype(tag)>;
          expect_same_box<io::vdb::StorageGrid<T>, T>(reader, g, lo, hi);
          // A box past the tree: background there.
          expect_same_box<io::vdb::StorageGrid<T>, T>(reader, g, lo.offsetBy(-5), hi.offsetBy(7));
        });
      }
    }
}

TEST(VdbTreeDecode, AnOpenVdbLevelSetDecodesAsOpenVdbReadsIt) {
  io::vdb::initialize();
  TempDir dir;
  // Inactive voxels at +background outside and -background inside (flags other than 0),
  // interior 8^3 and 128^3 tiles at -background, a second root child across x = 0.
  auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(60.0f, openvdb::Vec3f(20, 0, 0), 1.0f, 3.0f);
  sphere->tree().addTile(3, openvdb::Coord(8192, 0, 0), 7.5f, true);  // a root tile
  sphere->setName("ls");
  openvdb::io::File file(dir.file("ls.vdb"));
  file.write({sphere});
  file.close();
  const io::vdb::ArchiveReader reader(dir.file("ls.vdb"));
  std::mt19937 rng(5);
  for (int i = 0; i < 12; ++i) {
    const openvdb::Coord lo(int(rng() % 160) - 60, int(rng() % 140) - 70, int(rng() % 140) - 70);
    expect_same_box<openvdb::FloatGrid, float>(reader, 0, lo, lo.offsetBy(int(rng() % 40), int(rng() % 40), int(rng() % 40)));
  }
  expect_same_box<openvdb::FloatGrid, float>(reader, 0, {8190, 0, 0}, {8200, 5, 5});  // the root tile's edge
}

}  // namespace
}  // namespace eg::test
