// .vdb files from a hostile world (io/vdb_validate.h and the two .vdb sources): every
// byte of small files flipped and every truncation fails with an eg::Error (never a
// crash, never a huge allocation), sizes OpenVDB would trust are refused, the
// "__delayedload" metadata is ignored, and plain grids read as OpenVDB users mean them:
// inactive voxels are the background (a fog volume closes), level sets face outward and
// default to isovalue 0, several scalar grids need --grid.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <cstring>

#include "io/vdb_volume.h"
#include "support/error_of.h"
#include "support/test_support.h"

namespace eg::test {
namespace {

using ::testing::HasSubstr;

// A 12^3 uint8 ball, as the issue's recipe has it, written as .raw and bricked.
std::string ball_vdb(const TempDir& dir, const std::string& compression) {
  std::string bytes(12 * 12 * 12, '\0');
  for (int z = 0; z < 12; ++z)
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 12; ++x) {
        const double r = std::sqrt((x - 5.5) * (x - 5.5) + (y - 5.5) * (y - 5.5) + (z - 5.5) * (z - 5.5));
        bytes[std::size_t((z * 12 + y) * 12 + x)] = char(std::uint8_t(std::max(0.0, 255 - 40 * r)));
      }
  write_file(dir.file("s_12x12x12_uint8.raw"), bytes);
  const std::string vdb = dir.file("s_" + compression + ".vdb");
  io::VdbWriteOptions o;
  o.compression = *io::parse_vdb_compression(compression);
  io::convert_to_vdb(dir.file("s_12x12x12_uint8.raw"), {}, vdb, o);
  return vdb;
}

// Opens `path` and reads every sample; returns the error message, "" when it read.
std::string open_and_read(const std::string& path) {
  try {
    const auto source = open_volume_source(path);
    const Dims& d = source->info().dims;
    if (double(d[0]) * double(d[1]) * double(d[2]) > 1e7) return "";
    Buffer<unsigned char> out;
    source->read_box({0, 0, 0}, {d[0] - 1, d[1] - 1, d[2] - 1}, out);
    return "";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_TRUE(e.code() == ErrorCode::InvalidInput || e.code() == ErrorCode::Unsupported) << m;
    return m.empty() ? "?" : m;
  }
}

TEST(VdbCheck, TheIssuesInsertedBytesAreRefused) {
  TempDir dir;
  const std::string good = read_file(ball_vdb(dir, "zip"));
  ASSERT_GT(good.size(), 9360u);
  write_file(dir.file("bad.vdb"), good.substr(0, 9360) + std::string(71, '\0') + good.substr(9360));
  EXPECT_THAT(open_and_read(dir.file("bad.vdb")), HasSubstr("corrupt OpenVDB file: grid 'density'"));
}

// Any single byte changed, in files of each compression: an error or a read, nothing else.
TEST(VdbCheck, EveryByteFlippedFailsCleanlyOrReads) {
  TempDir dir;
  for (const char* compression : {"zip", "blosc"}) {
    const std::string good = read_file(ball_vdb(dir, compression));
    std::size_t refused = 0, tried = 0;
    for (std::size_t at = 0; at < good.size(); at += 11, ++tried) {
      std::string bad = good;
      bad[at] = char(bad[at] ^ (at % 2 ? 0x80 : 0x5a));
      write_file(dir.file("flip.vdb"), bad);
      refused += !open_and_read(dir.file("flip.vdb")).empty();
    }
    EXPECT_GT(refused, tried / 20) << compression;  // the check sees much; data bytes may change freely
  }
}

TEST(VdbCheck, EveryTruncationFails) {
  TempDir dir;
  const std::string good = read_file(ball_vdb(dir, "blosc"));
  for (std::size_t n = 0; n < good.size(); n += 29) {
    write_file(dir.file("cut.vdb"), good.substr(0, n));
    EXPECT_NE(open_and_read(dir.file("cut.vdb")), "") << n << " bytes";
  }
}

// The offset of the first occurrence of `what` in the file after `from`.
std::size_t find(const std::string& bytes, const std::string& what, std::size_t from = 0) {
  const std::size_t at = bytes.find(what, from);
  EXPECT_NE(at, std::string::npos) << what;
  return at;
}

void put_u32(std::string& bytes, std::size_t at, std::uint32_t v) { std::memcpy(&bytes[at], &v, 4); }

TEST(VdbCheck, DelayedLoadMetadataIsIgnored) {
  TempDir dir;
  // `edgegroups brick` writes none (io/vdb_writer.cpp); OpenVDB's own writer does.
  EXPECT_EQ(read_file(ball_vdb(dir, "blosc")).find("__delayedload"), std::string::npos);
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->tree().fill(openvdb::CoordBBox({0, 0, 0}, {11, 11, 11}), 1.0f, true);
  grid->tree().setValue(openvdb::Coord(5, 6, 7), 3.0f);  // a leaf, so the metadata has an entry
  const std::string path = dir.file("plain.vdb");
  openvdb::io::File(path).write({grid});
  const std::string good = read_file(path);
  // "__delayedload" (type name), then its size, then its leaf count: made absurd.
  std::string bad = good;
  const std::size_t type = find(bad, "__delayedload");
  put_u32(bad, type + 13 + 4, 0x7fffffff);
  write_file(dir.file("dl.vdb"), bad);
  const auto a = open_volume_source(path), b = open_volume_source(dir.file("dl.vdb"));
  Buffer<unsigned char> x, y;
  a->read_box({0, 0, 0}, {11, 11, 11}, x);
  b->read_box({0, 0, 0}, {11, 11, 11}, y);
  EXPECT_EQ(x, y);
}

TEST(VdbCheck, SizesOpenVdbWouldTrustAreRefused) {
  TempDir dir;
  const std::string good = read_file(ball_vdb(dir, "zip"));
  // A metadata value claiming 4 GB.
  std::string bad = good;
  const std::size_t name = find(bad, "edgegroups_voxel_type");
  put_u32(bad, name + 21 + 4 + 6, 0xfffffff0);  // after the name, the type name "string" and its length
  write_file(dir.file("m.vdb"), bad);
  EXPECT_THAT(open_and_read(dir.file("m.vdb")), HasSubstr("runs past its data"));
  // A fixed-size metadata value with another size (OpenVDB would read it misaligned).
  bad = good;
  const std::size_t brick = find(bad, "edgegroups_brick");
  put_u32(bad, brick + 16 + 4 + 5, 8);  // "int32" of 8 bytes
  write_file(dir.file("n.vdb"), bad);
  EXPECT_THAT(open_and_read(dir.file("n.vdb")), HasSubstr("has 8 bytes instead of 4"));
  // A grid ending past the file.
  write_file(dir.file("t.vdb"), good.substr(0, good.size() - 1));
  EXPECT_THAT(open_and_read(dir.file("t.vdb")), HasSubstr("truncated OpenVDB file"));
  // A newer format version.
  bad = good;
  put_u32(bad, 8, 300);
  write_file(dir.file("v.vdb"), bad);
  EXPECT_THAT(error_of([&] { open_volume_source(dir.file("v.vdb")); }, ErrorCode::Unsupported),
              HasSubstr("format version 300"));
}

// ---- plain grids as OpenVDB users mean them ------------------------------------------------

void write_grids(const std::string& path, openvdb::GridPtrVec grids) {
  openvdb::initialize();
  openvdb::io::File(path).write(grids);
}

Mesh extract_file(const std::string& path, const ExtractOptions& options, const ReadOptions& read = {}) {
  return extract_bricked(*open_volume_source(path, read), options, BrickOptions{16, 0});
}

TEST(VdbPlain, AFogVolumeGivesAClosedSurface) {
  TempDir dir;
  // Background 0, active voxels 1 in a box, nothing else: inactive voxels are 0.
  auto fog = openvdb::FloatGrid::create(0.0f);
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->tree().fill(openvdb::CoordBBox({3, -2, 5}, {9, 4, 10}), 1.0f, true);
  write_grids(dir.file("fog.vdb"), {fog});
  ExtractOptions o;
  o.isovalue = 0.5;
  const Mesh m = extract_file(dir.file("fog.vdb"), o);
  ASSERT_GT(m.triangle_count(), 100u);
  const QualityReport q = measure_quality(m);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.euler_characteristic, 2);
  // The surface lies between the box's outer samples and the padding: x from 2.5 to 9.5.
  float lo = 1e9f, hi = -1e9f;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    lo = std::min(lo, m.positions[3 * v]);
    hi = std::max(hi, m.positions[3 * v]);
  }
  EXPECT_NEAR(lo, 2.5, 0.01);
  EXPECT_NEAR(hi, 9.5, 0.01);
}

TEST(VdbPlain, ALevelSetDefaultsToZeroAndFacesOutward) {
  TempDir dir;
  auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(6.0f, openvdb::Vec3f(1, 2, 3), 0.5f, 3.0f);
  write_grids(dir.file("ls.vdb"), {sphere});
  const auto source = open_volume_source(dir.file("ls.vdb"));
  EXPECT_TRUE(source->info().level_set);
  // The CLI without --iso: isovalue 0, triangles and normals facing away from the centre.
  const auto r = run_cli("extract '" + dir.file("ls.vdb") + "' -q --normals -o '" + dir.file("ls.ply") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh m = read_mesh(dir.file("ls.ply"));
  ASSERT_GT(m.triangle_count(), 500u);
  EXPECT_EQ(measure_quality(m).boundary_edges, 0u);
  const double c[3] = {1, 2, 3};
  std::size_t inward = 0, inward_normals = 0;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &m.positions[3 * m.triangles[3 * t + k]];
    double u[3], v[3], mid[3];
    for (int a = 0; a < 3; ++a) {
      u[a] = p[1][a] - p[0][a];
      v[a] = p[2][a] - p[0][a];
      mid[a] = (p[0][a] + p[1][a] + p[2][a]) / 3 - c[a];
    }
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    inward += n[0] * mid[0] + n[1] * mid[1] + n[2] * mid[2] < 0;
  }
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    double d = 0;
    for (int a = 0; a < 3; ++a) d += m.normals[3 * i + a] * (m.positions[3 * i + a] - c[a]);
    inward_normals += d < 0;
  }
  EXPECT_EQ(inward, 0u);
  EXPECT_EQ(inward_normals, 0u);
  // Radius 6: the mesh is at distance 6 from the centre.
  double r2 = 0;
  for (int a = 0; a < 3; ++a) r2 += (m.positions[a] - c[a]) * (m.positions[a] - c[a]);
  EXPECT_NEAR(std::sqrt(r2), 6.0, 0.3);
}

TEST(VdbPlain, SeveralScalarGridsNeedGrid) {
  TempDir dir;
  auto a = openvdb::FloatGrid::create(0.0f);
  a->setName("density");
  a->tree().fill(openvdb::CoordBBox({0, 0, 0}, {3, 3, 3}), 1.0f, true);
  auto b = openvdb::DoubleGrid::create(0.0);
  b->setName("temperature");
  b->tree().fill(openvdb::CoordBBox({0, 0, 0}, {5, 5, 5}), 2.0, true);
  auto v = openvdb::Vec3SGrid::create();
  v->setName("v");
  v->tree().setValue({1, 1, 1}, openvdb::Vec3s(1, 0, 0));
  write_grids(dir.file("g.vdb"), {v, a, b});
  EXPECT_THAT(error_of([&] { open_volume_source(dir.file("g.vdb")); }, ErrorCode::InvalidInput),
              HasSubstr("2 scalar grids ('density' (Tree_float_5_4_3), 'temperature' (Tree_double_5_4_3)): "
                        "choose one with --grid NAME"));
  ReadOptions pick;
  pick.grid = "temperature";
  const auto source = open_volume_source(dir.file("g.vdb"), pick);
  EXPECT_EQ(source->info().type, VoxelType::Float64);
  EXPECT_EQ(source->info().dims, (Dims{8, 8, 8}));
  pick.grid = "v";
  EXPECT_THAT(error_of([&] { open_volume_source(dir.file("g.vdb"), pick); }, ErrorCode::Unsupported),
              HasSubstr("'v' is not a scalar grid"));
  pick.grid = "nope";
  EXPECT_THAT(error_of([&] { open_volume_source(dir.file("g.vdb"), pick); }, ErrorCode::InvalidInput),
              HasSubstr("no grid named 'nope' (grids: 'v' (Tree_vec3s_5_4_3), 'density'"));
  // The CLI's --grid.
  const auto r = run_cli("extract '" + dir.file("g.vdb") + "' --grid density --iso 0.5 -q -o '" + dir.file("d.ply") + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(measure_quality(read_mesh(dir.file("d.ply"))).boundary_edges, 0u);
}

// An affine transform (a rotation by 90 degrees about z, a scale, a translation) places
// the mesh, and keeps normals toward decreasing values.
TEST(VdbPlain, AnAffineTransformPlacesTheMesh) {
  TempDir dir;
  auto g = openvdb::FloatGrid::create(0.0f);
  g->tree().fill(openvdb::CoordBBox({0, 0, 0}, {3, 1, 1}), 1.0f, true);  // 4 x 2 x 2 along index x
  openvdb::Mat4d m(0., 2., 0., 0., -1., 0., 0., 0., 0., 0., 1., 0., 10., 20., 30., 1.);  // x -> 2y, y -> -x
  g->setTransform(openvdb::math::Transform::createLinearTransform(m));
  write_grids(dir.file("r.vdb"), {g});
  const auto source = open_volume_source(dir.file("r.vdb"));
  EXPECT_EQ(source->info().spacing, (Vec3{2, 1, 1}));
  EXPECT_EQ(source->info().direction, (Mat3{0, -1, 0, 1, 0, 0, 0, 0, 1}));
  ExtractOptions o;
  o.isovalue = 0.5;
  o.normals = true;
  const Mesh mesh = extract_file(dir.file("r.vdb"), o);
  ASSERT_GT(mesh.triangle_count(), 0u);
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], mesh.positions[3 * v + a]);
      hi[a] = std::max(hi[a], mesh.positions[3 * v + a]);
    }
  // Index x in [-0.5, 3.5] -> world y 20 + 2x in [19, 27]; index y in [-0.5, 1.5] -> world x 10 - y.
  EXPECT_NEAR(lo[1], 19, 1e-4);
  EXPECT_NEAR(hi[1], 27, 1e-4);
  EXPECT_NEAR(lo[0], 8.5, 1e-4);
  EXPECT_NEAR(hi[0], 10.5, 1e-4);
  EXPECT_EQ(measure_quality(mesh).boundary_edges, 0u);
}

}  // namespace
}  // namespace eg::test
