// Bricked OpenVDB volumes (io/vdb_volume.h): convert_to_vdb keeps every voxel type
// exactly, open_vdb_source reads any box back, stored ranges round-trip, many tile grids read
// as one volume (also through a cache too small to keep any), plain .vdb files from
// OpenVDB itself open, bad files fail with one line, and the `edgegroups brick` command.
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <tbb/task_arena.h>

#include <thread>

#include "io/vdb_box_copy.h"
#include "io/vdb_grid.h"
#include "io/vdb_volume.h"
#include "support/test_support.h"
#include "support/volume_samples.h"

namespace eg::test {
namespace {

std::string raw_name(const Dims& d, VoxelType t) {
  return "v_" + std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]) + "_" +
         voxel_type_name(t) + ".raw";
}

struct Converted {
  std::string bytes;
  std::string vdb;
  io::VdbWriteReport report;
};

Converted convert(const TempDir& dir, const Dims& d, VoxelType t, io::VdbWriteOptions options = {}, unsigned seed = 1) {
  Converted c;
  c.bytes = random_volume(d, t, seed);
  const std::string raw = dir.file(raw_name(d, t));
  write_file(raw, c.bytes);
  c.vdb = dir.file("v.vdb");
  c.report = io::convert_to_vdb(raw, {}, c.vdb, options);
  return c;
}

void expect_error(const std::string& path, ErrorCode code, const std::string& part) {
  try {
    const auto source = open_volume_source(path);
    Buffer<unsigned char> out;
    const Dims& d = source->info().dims;
    source->read_box({0, 0, 0}, {d[0] - 1, d[1] - 1, d[2] - 1}, out);
    ADD_FAILURE() << path << ": no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST(VdbVolume, EveryVoxelTypeRoundTripsExactlyWithPartialBricks) {
  const Dims d{70, 33, 25};  // z 25: a uniform 8^3 leaf of 7s at grid indices 8..15 (samples 7..14)
  for (VoxelType t : kEveryType) {
    SCOPED_TRACE(voxel_type_name(t));
    TempDir dir;
    io::VdbWriteOptions options;
    options.brick = 32;
    const Converted c = convert(dir, d, t, options);
    EXPECT_EQ(c.report.tile, 64);
    EXPECT_EQ(c.report.grids, 2);  // x in [0, 64) and [64, 70)
    EXPECT_EQ(c.report.bytes_in, std::int64_t(c.bytes.size()));
    EXPECT_GT(c.report.tiles, 0);  // the uniform regions
    const auto source = open_volume_source(c.vdb);
    EXPECT_EQ(source->info().dims, d);
    EXPECT_EQ(source->info().type, t);
    expect_boxes_match(*source, c.bytes, 30);
    const auto ranges = source->stored_ranges(32);
    ASSERT_TRUE(ranges.has_value());
    expect_same_ranges(*ranges, brute_force_ranges(c.bytes, d, t, 32));
    EXPECT_FALSE(source->stored_ranges(64).has_value());
  }
}

TEST(VdbVolume, ManyTileGridsReadAsOneVolume) {
  const Dims d{40, 20, 75};
  for (VoxelType t : {VoxelType::UInt16, VoxelType::Float64}) {
    SCOPED_TRACE(voxel_type_name(t));
    TempDir dir;
    io::VdbWriteOptions options;
    options.brick = 8;
    options.tile = 16;  // 3 x 2 x 5 tiles, partial ones on every axis
    const Converted c = convert(dir, d, t, options);
    EXPECT_EQ(c.report.grids, 30);
    const auto source = open_volume_source(c.vdb);
    EXPECT_EQ(source->info().dims, d);
    expect_boxes_match(*source, c.bytes, 40);
    expect_same_ranges(*source->stored_ranges(8), brute_force_ranges(c.bytes, d, t, 8));
    EXPECT_GT(source->file_bytes_read(), 0u);
    // Each tile is an ordinary grid of the file, holding its box's samples as active voxels.
    openvdb::io::File file(c.vdb);
    file.open();
    const openvdb::GridPtrVecPtr grids = file.getGrids();
    ASSERT_EQ(grids->size(), 30u);
    const openvdb::GridBase& last = *(*grids)[29];
    EXPECT_EQ(last.getName(), "density_2_1_4");
    // Format 4: the tree holds the tile's own samples at grid index = sample index (the
    // apron is beside it, io/vdb_apron.h): the last tile [32, 39] x [16, 19] x [64, 74].
    EXPECT_EQ(last.evalActiveVoxelBoundingBox(), openvdb::CoordBBox({32, 16, 64}, {39, 19, 74}));
    EXPECT_TRUE(last.getMetadata<openvdb::StringMetadata>(io::vdb::kApronKey));  // its apron below
    EXPECT_EQ((*grids)[0]->evalActiveVoxelBoundingBox(), openvdb::CoordBBox({0, 0, 0}, {15, 15, 15}));
  }
}

TEST(VdbVolume, ATinyCacheReadsTilesAgainAndAgrees) {
  TempDir dir;
  io::VdbWriteOptions options;
  options.brick = 8;
  options.tile = 8;
  const Dims d{30, 20, 25};
  const Converted c = convert(dir, d, VoxelType::Float32, options);
  ReadOptions tiny;
  tiny.cache_bytes = 1;  // keeps only the tile just read
  const auto source = open_volume_source(c.vdb, tiny);
  expect_boxes_match(*source, c.bytes, 12);
  const std::uint64_t once = source->file_bytes_read();
  expect_boxes_match(*source, c.bytes, 12);
  EXPECT_EQ(source->file_bytes_read(), 2 * once);  // nothing was kept
  const auto roomy = open_volume_source(c.vdb);
  expect_boxes_match(*roomy, c.bytes, 12);
  const std::uint64_t all = roomy->file_bytes_read();
  expect_boxes_match(*roomy, c.bytes, 12);
  EXPECT_EQ(roomy->file_bytes_read(), all);  // everything was
}

// A converted file whose tile grids were tampered with by another tool: each way is
// refused with one line naming the problem, at open or at the first read of that tile.
TEST(VdbVolume, TamperedTileGridsAreRefused) {
  openvdb::initialize();
  TempDir dir;
  io::VdbWriteOptions options;
  options.brick = 8;
  options.tile = 8;
  const Converted c = convert(dir, {20, 12, 9}, VoxelType::Float32, options);  // 3 x 2 x 2 tiles
  openvdb::io::File in(c.vdb);
  in.open();
  const openvdb::GridPtrVecPtr by_name = in.getGrids();  // in name order, not file order
  in.close();
  ASSERT_EQ(by_name->size(), 12u);
  openvdb::GridPtrVec grids;  // in file order: tiles x fastest
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i)
        for (const auto& g : *by_name)
          if (g->getName() == "density_" + std::to_string(i) + "_" + std::to_string(j) + "_" + std::to_string(k))
            grids.push_back(g);
  ASSERT_EQ(grids.size(), 12u);
  const auto rewrite = [&](const std::string& name, auto&& change) {
    openvdb::GridPtrVec copy;
    for (const auto& g : grids) copy.push_back(g->deepCopyGrid());
    change(copy);
    openvdb::io::File(dir.file(name)).write(copy);
    return dir.file(name);
  };
  expect_error(rewrite("dropped.vdb", [](openvdb::GridPtrVec& g) { g.pop_back(); }), ErrorCode::InvalidInput,
               "the file holds 11 grids, its tiles need 12");
  expect_error(rewrite("swapped.vdb", [](openvdb::GridPtrVec& g) { std::swap(g[1], g[2]); }), ErrorCode::InvalidInput,
               "not the grid of tile density_1_0_0");
  expect_error(rewrite("moved.vdb",
                       [](openvdb::GridPtrVec& g) {
                         g[5]->insertMeta("edgegroups_box_min", openvdb::Vec3IMetadata(openvdb::Vec3i(0, 0, 0)));
                       }),
               ErrorCode::InvalidInput, "does not hold the box of its tile");
}

TEST(VdbVolume, FilesOfTheSlabFormatAreRefusedWithAHint) {
  openvdb::initialize();
  TempDir dir;
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  grid->tree().setValue({1, 1, 1}, 1.0f);
  grid->insertMeta("edgegroups_format", openvdb::Int32Metadata(1));
  openvdb::io::File(dir.file("old.vdb")).write({grid});
  expect_error(dir.file("old.vdb"), ErrorCode::Unsupported, "convert the volume again with `edgegroups brick`");
}

TEST(VdbVolume, TilesEndingOneSliceBeforeTheLastKeepAllRanges) {
  // z = 33 with tiles of 32: the second tile layer holds the last sample layer only.
  TempDir dir;
  io::VdbWriteOptions options;
  options.brick = 32;
  options.tile = 32;
  const Dims d{9, 10, 33};
  const Converted c = convert(dir, d, VoxelType::Int8, options);
  EXPECT_EQ(c.report.grids, 2);
  const auto source = open_volume_source(c.vdb);
  expect_boxes_match(*source, c.bytes, 20);
  expect_same_ranges(*source->stored_ranges(32), brute_force_ranges(c.bytes, d, VoxelType::Int8, 32));
}

TEST(VdbVolume, LargeUniformRegionsBecomeOneTile) {
  TempDir dir;
  // Tiles of 128: a tile's tree holds its own samples, [128 t, 128 t + 127] at grid
  // index = sample index (format 4), so each tile inside the volume is one node region.
  const Dims d{258, 257, 256};
  std::string bytes(std::size_t(d[0] * d[1] * d[2]), '\x05');
  bytes[bytes.size() - 1] = 9;
  write_file(dir.file("u.raw"), bytes);
  io::VdbWriteOptions options;
  options.tile = 128;  // tiles of one node region (the default 64 are 8^3 tiles)
  const auto r = io::convert_to_vdb(dir.file("u.raw"), {d, VoxelType::UInt8, {}, {}}, dir.file("u.vdb"), options);
  EXPECT_EQ(r.grids, 18);
  // The 8 tiles with x, y, z < 256 are one tile each; the others hold no whole 8^3 block
  // (x = 256, 257 and y = 256 are partial blocks; the one 9 is at (257, 256, 255)).
  EXPECT_EQ(r.tiles, 8);
  EXPECT_LT(r.bytes_out, 1000000);  // most of it the partial blocks' leaves
  EXPECT_GT(r.apron_bytes, 0);
  const auto source = open_volume_source(dir.file("u.vdb"));
  expect_boxes_match(*source, bytes, 10);
}

TEST(VdbVolume, EveryCompressionRoundTrips) {
  for (auto compression : {io::VdbCompression::Blosc, io::VdbCompression::Zip, io::VdbCompression::None}) {
    SCOPED_TRACE(io::vdb_compression_name(compression));
    TempDir dir;
    io::VdbWriteOptions options;
    options.compression = compression;
    const Converted c = convert(dir, {20, 30, 10}, VoxelType::Float32, options);
    expect_boxes_match(*open_volume_source(c.vdb), c.bytes, 10);
  }
}

TEST(VdbVolume, SameBytesForAnyThreadCount) {
  // Tiles are built and compressed in parallel and written in file order: the file must
  // not depend on the threads. Several tile layers, partial tiles, every compression.
  for (auto compression : {io::VdbCompression::Blosc, io::VdbCompression::Zip, io::VdbCompression::None}) {
    SCOPED_TRACE(io::vdb_compression_name(compression));
    TempDir dir;
    const Dims d{150, 70, 140};
    const std::string raw = dir.file(raw_name(d, VoxelType::UInt8));
    write_file(raw, random_volume(d, VoxelType::UInt8, 7));
    io::VdbWriteOptions options;
    options.compression = compression;
    std::string first;
    for (int threads : {1, 2, 3}) {
      const std::string out = dir.file("t" + std::to_string(threads) + ".vdb");
      tbb::task_arena(threads).execute([&] { io::convert_to_vdb(raw, {}, out, options); });
      const std::string bytes = read_file(out);
      ASSERT_GT(bytes.size(), 1000u);
      if (first.empty()) first = bytes;
      EXPECT_TRUE(bytes == first) << threads << " threads";
    }
    expect_boxes_match(*open_volume_source(dir.file("t2.vdb")), read_file(raw), 10);
  }
}

TEST(VdbVolume, GeometryIsKeptInMetadataAndTransform) {
  TempDir dir;
  const Dims d{12, 10, 9};
  const std::string bytes = random_volume(d, VoxelType::UInt8);
  write_file(dir.file("g.raw"), bytes);
  ReadOptions ro{d, VoxelType::UInt8, Vec3{0.5, 0.75, 2.0}, Vec3{-1, 2, 3.5}};
  io::convert_to_vdb(dir.file("g.raw"), ro, dir.file("g.vdb"));
  const auto source = open_volume_source(dir.file("g.vdb"));
  EXPECT_EQ(source->info().spacing, (Vec3{0.5, 0.75, 2.0}));
  EXPECT_EQ(source->info().origin, (Vec3{-1, 2, 3.5}));
  openvdb::io::File file(dir.file("g.vdb"));
  file.open();
  const auto grid = file.readGrid("density");
  const openvdb::Vec3d w = grid->indexToWorld(openvdb::Vec3d(2, 4, 1));  // grid index = sample index
  EXPECT_DOUBLE_EQ(w.x(), -1 + 2 * 0.5);
  EXPECT_DOUBLE_EQ(w.y(), 2 + 4 * 0.75);
  EXPECT_DOUBLE_EQ(w.z(), 3.5 + 1 * 2.0);
  // Overrides win over the file.
  const auto moved = open_volume_source(dir.file("g.vdb"), {std::nullopt, std::nullopt, Vec3{1, 1, 1}, Vec3{0, 0, 0}});
  EXPECT_EQ(moved->info().spacing, (Vec3{1, 1, 1}));
}

TEST(VdbVolume, ConcurrentReadsAgree) {
  TempDir dir;
  io::VdbWriteOptions options;
  options.brick = 8;
  options.tile = 16;
  const Dims d{50, 40, 140};  // 4 x 3 x 9 tiles
  const Converted c = convert(dir, d, VoxelType::Int16, options);
  ReadOptions small;
  small.cache_bytes = 200000;  // a few tiles: threads evict what others read
  const auto source = open_volume_source(c.vdb, small);
  std::vector<std::thread> threads;
  std::vector<int> ok(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::mt19937 rng(t);
      Buffer<unsigned char> out;
      int good = 0;
      for (int i = 0; i < 30; ++i) {
        Dims lo{}, hi{};
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::int64_t(rng() % std::uint64_t(d[a]));
          hi[a] = std::min(d[a] - 1, lo[a] + std::int64_t(rng() % 40));
        }
        source->read_box(lo, hi, out);
        good += as_string(out) == box_of(c.bytes, d, VoxelType::Int16, lo, hi);
      }
      ok[std::size_t(t)] = good;
    });
  for (auto& th : threads) th.join();
  for (int g : ok) EXPECT_EQ(g, 30);
}

TEST(VdbVolume, PlainFloatGridFromOpenVdbOpens) {
  openvdb::initialize();
  TempDir dir;
  auto grid = openvdb::FloatGrid::create(-1.0f);
  grid->setName("sdf");
  grid->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  grid->transform().postTranslate(openvdb::Vec3d(1, 2, 3));
  auto acc = grid->getAccessor();
  const openvdb::Coord lo(-3, 2, 5), hi(12, 9, 20);
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x)
        if ((x + y + z) % 5 != 0 || x == lo.x() || x == hi.x()) acc.setValue({x, y, z}, float(x * 100 + y * 10 + z));
  grid->tree().addTile(1, openvdb::Coord(0, 0, 16), 42.0f, false);  // an inactive tile inside the box
  openvdb::io::File(dir.file("plain.vdb")).write({grid});

  // The active box padded by one voxel (the background closes the surface there).
  const auto source = open_volume_source(dir.file("plain.vdb"));
  const VolumeInfo& info = source->info();
  EXPECT_EQ(info.type, VoxelType::Float32);
  EXPECT_EQ(info.dims, (Dims{18, 10, 18}));
  EXPECT_EQ(info.spacing, (Vec3{0.5, 0.5, 0.5}));
  EXPECT_EQ(info.origin, (Vec3{1 - 2.0, 2 + 0.5, 3 + 2.0}));
  EXPECT_EQ(info.direction, kIdentity);
  EXPECT_FALSE(info.level_set);
  EXPECT_FALSE(source->stored_ranges(64).has_value());
  Buffer<unsigned char> out;
  source->read_box({0, 0, 0}, {17, 9, 17}, out);
  const float* v = reinterpret_cast<const float*>(out.data());
  const openvdb::Coord first = lo.offsetBy(-1);
  for (int z = 0; z < 18; ++z)
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 18; ++x)
        ASSERT_EQ(v[(z * 10 + y) * 18 + x], acc.getValue(first.offsetBy(x, y, z))) << x << " " << y << " " << z;
  EXPECT_EQ(v[0], -1.0f);  // the background
}

TEST(VdbVolume, PlainIntegerGridsOpen) {
  openvdb::initialize();
  TempDir dir;
  auto grid = openvdb::Int64Grid::create(0);
  grid->tree().setValue({1, 1, 1}, std::int64_t(1) << 40);
  grid->tree().setValue({2, 3, 4}, -5);
  openvdb::io::File(dir.file("i.vdb")).write({grid});
  const auto source = open_volume_source(dir.file("i.vdb"));
  EXPECT_EQ(source->info().type, VoxelType::Float64);
  EXPECT_EQ(source->info().dims, (Dims{4, 5, 6}));
  Buffer<unsigned char> out;
  source->read_box({1, 1, 1}, {1, 1, 1}, out);
  EXPECT_EQ(reinterpret_cast<const double*>(out.data())[0], double(std::int64_t(1) << 40));
  source->read_box({2, 3, 4}, {2, 3, 4}, out);
  EXPECT_EQ(reinterpret_cast<const double*>(out.data())[0], -5.0);
  source->read_box({0, 0, 0}, {0, 0, 0}, out);
  EXPECT_EQ(reinterpret_cast<const double*>(out.data())[0], 0.0);
}

TEST(VdbVolume, VectorGridsAreRefused) {
  openvdb::initialize();
  TempDir dir;
  auto grid = openvdb::Vec3SGrid::create();
  grid->setName("velocity");
  grid->tree().setValue({1, 2, 3}, openvdb::Vec3s(1, 2, 3));
  openvdb::io::File(dir.file("vec.vdb")).write({grid});
  expect_error(dir.file("vec.vdb"), ErrorCode::Unsupported, "no scalar grid (grids: 'velocity' (Tree_vec3s_5_4_3)");
}

TEST(VdbVolume, TruncatedAndGarbageFilesFailWithOneLine) {
  TempDir dir;
  io::VdbWriteOptions options;
  options.brick = 16;
  options.tile = 16;
  const Converted c = convert(dir, {40, 30, 70}, VoxelType::Float32, options);
  const std::string whole = read_file(c.vdb);
  for (double f : {0.0, 0.001, 0.01, 0.05, 0.2, 0.4, 0.5, 0.7, 0.9, 0.99, 0.999}) {
    const std::size_t n = std::size_t(double(whole.size()) * f);
    SCOPED_TRACE("cut at " + std::to_string(n) + " of " + std::to_string(whole.size()));
    write_file(dir.file("cut.vdb"), whole.substr(0, n));
    expect_error(dir.file("cut.vdb"), ErrorCode::InvalidInput, dir.file("cut.vdb"));
  }
  std::mt19937 rng(5);
  std::string garbage(5000, '\0');
  for (char& ch : garbage) ch = char(rng());
  write_file(dir.file("garbage.vdb"), garbage);
  expect_error(dir.file("garbage.vdb"), ErrorCode::InvalidInput, "garbage.vdb");
  expect_error(dir.file("missing.vdb"), ErrorCode::IoError, "missing.vdb");
}

TEST(VdbVolume, BadOptionsAndInputsFailBeforeWriting) {
  TempDir dir;
  write_file(dir.file("v_4x4x4_uint8.raw"), std::string(64, '\1'));
  io::VdbWriteOptions bad;
  bad.brick = 12;
  EXPECT_THROW(io::convert_to_vdb(dir.file("v_4x4x4_uint8.raw"), {}, dir.file("o.vdb"), bad), Error);
  bad.brick = 16;
  bad.tile = 24;  // not whole bricks
  EXPECT_THROW(io::convert_to_vdb(dir.file("v_4x4x4_uint8.raw"), {}, dir.file("o.vdb"), bad), Error);
  write_file(dir.file("short_4x4x4_uint8.raw"), std::string(60, '\1'));
  EXPECT_THROW(io::convert_to_vdb(dir.file("short_4x4x4_uint8.raw"), {}, dir.file("o.vdb")), Error);
  EXPECT_THROW(io::convert_to_vdb(dir.file("v_4x4x4_uint8.raw"), {}, dir.file("nodir/o.vdb")), Error);
  try {
    io::convert_to_vdb(dir.file("v_4x4x4_uint8.raw"), {}, dir.file("o.ply"));
    ADD_FAILURE() << "an output not ending in .vdb was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_NE(std::string(e.what()).find("must end with .vdb"), std::string::npos) << e.what();
  }
  EXPECT_EQ(list_dir(dir.path()).size(), 2u);  // no output, no temporary
}

TEST(VdbVolume, CancelLeavesNothing) {
  TempDir dir;
  write_file(dir.file("v_16x16x40_uint8.raw"), random_volume({16, 16, 40}, VoxelType::UInt8));
  io::VdbWriteOptions options;
  options.brick = 8;
  options.tile = 8;
  try {
    io::convert_to_vdb(dir.file("v_16x16x40_uint8.raw"), {}, dir.file("o.vdb"), options, [](double f) { return f < 0.5; });
    ADD_FAILURE() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
  }
  EXPECT_EQ(list_dir(dir.path()).size(), 1u);
}

TEST(BrickCommand, ConvertsAndReports) {
  TempDir dir;
  const Dims d{30, 20, 10};
  const std::string bytes = random_volume(d, VoxelType::UInt16);
  write_file(dir.file("in.raw"), bytes);
  const CliResult r = run_cli("brick '" + dir.file("in.raw") + "' -o '" + dir.file("out.vdb") +
                              "' --dims 30 20 10 --type uint16 --brick 32 --compression zip --spacing 1 1 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("6000 voxels"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MB/s"), std::string::npos) << r.out;
  const auto source = open_volume_source(dir.file("out.vdb"));
  EXPECT_EQ(source->info().spacing, (Vec3{1, 1, 2}));
  expect_boxes_match(*source, bytes, 5);
  EXPECT_TRUE(source->stored_ranges(32).has_value());
  EXPECT_EQ(run_cli("brick '" + dir.file("in.raw") + "' -o '" + dir.file("q.vdb") + "' --dims 30 20 10 --type uint16 -q").out, "");
  // Any multiple of 8 the library takes, the CLI takes (one rule): ranges for bricks of 16.
  ASSERT_EQ(run_cli("brick '" + dir.file("in.raw") + "' -o '" + dir.file("b16.vdb") + "' --dims 30 20 10 --type uint16 --brick 16 -q").exit_code, 0);
  const auto b16 = open_volume_source(dir.file("b16.vdb"));
  EXPECT_TRUE(b16->stored_ranges(16).has_value());
  EXPECT_FALSE(b16->stored_ranges(32).has_value());
  expect_boxes_match(*b16, bytes, 5);
}

TEST(BrickCommand, ErrorsAreOneLineAndLeaveNothing) {
  TempDir dir;
  write_file(dir.file("in_4x4x4_uint8.raw"), std::string(64, '\2'));
  const std::string in = "'" + dir.file("in_4x4x4_uint8.raw") + "'";
  for (const std::string& args :
       {"brick " + in + " -o '" + dir.file("no/such/dir/o.vdb") + "'", "brick " + in + " -o '" + dir.file("o.vdb") + "' --brick 12",
        "brick " + in + " -o '" + dir.file("o.vdb") + "' --compression lz4", "brick " + in + " -o '" + dir.file("o.ply") + "'",
        "brick '" + dir.file("missing.raw") + "' -o '" + dir.file("o.vdb") + "'",
        "brick " + in + " -o '" + dir.file("o.vdb") + "' --dims 5 5 5"}) {
    SCOPED_TRACE(args);
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_EQ(list_dir(dir.path()).size(), 1u);
  const CliResult help = run_cli("brick --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--compression"), std::string::npos);
}

}  // namespace
}  // namespace eg::test

namespace eg::test {
namespace {

// The SIMD conversion of 8 leaf values gives what the scalar one gives, for values a
// corrupt file may hold too (NaN, infinities, out of range, fractions, -0.0).
template <class T>
void expect_same_conversions() {
  const float lo = float(std::numeric_limits<T>::min()), hi = float(std::numeric_limits<T>::max());
  const float special[] = {std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::infinity(),
                           std::numeric_limits<float>::infinity(), lo - 1, lo, lo + 0.75f, -0.0f, 0.5f, 1, 7,
                           hi - 0.25f, hi, hi + 1, 1e30f, -1e30f, -std::numeric_limits<float>::quiet_NaN()};
  const std::size_t n = sizeof special / sizeof special[0];
  for (std::size_t at = 0; at + 8 <= 2 * n; ++at) {
    float in[8];
    for (int z = 0; z < 8; ++z) in[z] = special[(at + std::size_t(z)) % n];
    T out[8];
    io::vdb::voxel_values8(in, out);
    for (int z = 0; z < 8; ++z) EXPECT_EQ(out[z], io::vdb::voxel_value<T>(in[z])) << in[z];
  }
}

TEST(VdbVolume, LeafValuesConvertAsOneByOne) {
  expect_same_conversions<std::uint8_t>();
  expect_same_conversions<std::int8_t>();
  expect_same_conversions<std::uint16_t>();
  expect_same_conversions<std::int16_t>();
}

}  // namespace
}  // namespace eg::test
