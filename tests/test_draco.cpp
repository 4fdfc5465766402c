// Draco (.drc) files: what we encode decodes, with the Draco library itself and with
// its draco_decoder tool, to the same mesh up to quantization; read_mesh reads it back;
// bad options and corrupt files are errors, not crashes.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"
#include "io/mesh_draco_header.h"
#include "support/error_of.h"
#include "support/mesh_match.h"
#include "support/mesh_pieces.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;
using test::error_of;
using test::expect_same_up_to_quantization;
using test::half_step;
using test::match_vertices;

// A sphere of radius 20 on a 48^3 grid with spacing 0.5: about 20k triangles.
Mesh sphere_mesh(bool normals = true, bool face_groups = true) {
  const Dims dims{48, 48, 48};
  const std::vector<float> field = test::sphere_field(dims, {23.5, 23.5, 23.5}, 20.0);
  ExtractOptions options = ExtractOptions::plain(0.0);
  options.normals = normals;
  options.face_groups = face_groups;
  return extract(test::view_of(field, dims, {0.5, 0.5, 0.5}, {-3, 1, 2}), options);
}

// The Draco library's own view of a file: positions and faces, nothing of ours.
Mesh decode_with_draco(const std::string& bytes) {
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  EXPECT_TRUE(decoded.ok()) << decoded.status().error_msg_string();
  Mesh m;
  if (!decoded.ok()) return m;
  const draco::Mesh& dm = *decoded.value();
  const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  EXPECT_NE(pos, nullptr);
  if (!pos) return m;
  m.positions.resize(3 * pos->size());
  for (draco::AttributeValueIndex v(0); v < pos->size(); ++v) pos->ConvertValue<float, 3>(v, &m.positions[3 * v.value()]);
  for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) m.triangles.push_back(pos->mapped_index(dm.face(f)[k]).value());
  return m;
}

TEST(Draco, DecodesWithinQuantizationError) {
  test::TempDir dir;
  const Mesh m = sphere_mesh(false, false);
  ASSERT_GT(m.triangle_count(), 10000u);
  for (const int bits : {16, 12, 10}) {
    SCOPED_TRACE(bits);
    write_mesh(dir.file("m.drc"), m, MeshWriteOptions{bits});
    const Mesh decoded = decode_with_draco(test::read_file(dir.file("m.drc")));
    expect_same_up_to_quantization(m, decoded, half_step(m, bits) * (1 + 1e-4) + 1e-6);
  }
}

TEST(Draco, ReadMeshKeepsNormalsAndFaceGroups) {
  test::TempDir dir;
  const Mesh m = sphere_mesh();
  ASSERT_FALSE(m.face_groups.empty());
  write_mesh(dir.file("m.drc"), m);
  const Mesh back = read_mesh(dir.file("m.drc"));
  ASSERT_EQ(back.face_groups.size(), back.triangle_count());
  expect_same_up_to_quantization(m, back, half_step(m, 16) * (1 + 1e-4) + 1e-6);
}

TEST(Draco, SmallerThanPly) {
  test::TempDir dir;
  const Mesh m = sphere_mesh(false, false);
  write_mesh(dir.file("m.ply"), m);
  write_mesh(dir.file("m.drc"), m, MeshWriteOptions{12});
  EXPECT_LT(test::read_file(dir.file("m.drc")).size() * 5, test::read_file(dir.file("m.ply")).size());
}

TEST(Draco, DracoDecoderToolReadsOurFiles) {
  const char* tool = "/usr/bin/draco_decoder";
  if (!test::file_exists(tool)) GTEST_SKIP() << "draco_decoder not installed (Debian package draco)";
  test::TempDir dir;
  const Mesh m = sphere_mesh();
  write_mesh(dir.file("m.drc"), m);
  const std::string cmd = std::string(tool) + " -i '" + dir.file("m.drc") + "' -o '" + dir.file("d.obj") + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const Mesh decoded = read_mesh(dir.file("d.obj"));
  // Face groups live in the metadata: the tool sees the welded mesh, one vertex each.
  EXPECT_EQ(decoded.triangle_count(), m.triangle_count());
  EXPECT_EQ(decoded.vertex_count(), m.vertex_count());
  EXPECT_EQ(measure_quality(decoded).boundary_edges, 0u);
  Mesh plain = m;
  plain.normals = {};
  plain.face_groups = {};
  expect_same_up_to_quantization(plain, decoded, half_step(m, 16) * (1 + 1e-4) + 1e-6);
}

TEST(Draco, FaceGroupsFollowTheDecodedFaces) {
  // Every table and cut policy orders faces differently; the groups must follow each.
  test::TempDir dir;
  const Dims dims{40, 36, 30};
  const std::vector<float> field = test::torus_field(dims, {19.5, 17.5, 14.5}, 11.0, 4.5);
  for (const ExtractOptions base : {ExtractOptions::plain(0.0), ExtractOptions::quality(0.0)}) {
    ExtractOptions options = base;
    options.face_groups = true;
    const Mesh m = extract(test::view_of(field, dims), options);
    for (const int bits : {16, 11}) {
      write_mesh(dir.file("g.drc"), m, MeshWriteOptions{bits});
      expect_same_up_to_quantization(m, read_mesh(dir.file("g.drc")), half_step(m, bits) * (1 + 1e-4) + 1e-6);
    }
  }
}

TEST(Draco, FaceGroupsCostLittle) {
  test::TempDir dir;
  const Mesh with = sphere_mesh(false, true);
  Mesh without = with;
  without.face_groups = {};
  write_mesh(dir.file("with.drc"), with);
  write_mesh(dir.file("without.drc"), without);
  const std::size_t a = test::read_file(dir.file("with.drc")).size(), b = test::read_file(dir.file("without.drc")).size();
  EXPECT_GT(a, b);
  EXPECT_LT(a - b, with.triangle_count() / 2);  // under 4 bits per triangle (0..7 in a byte, deflated)
}

TEST(Draco, ValuesRoundTripExactly) {
  test::TempDir dir;
  Mesh m = sphere_mesh(true, false);
  m.values.resize(m.vertex_count());
  for (std::size_t v = 0; v < m.vertex_count(); ++v) m.values[v] = m.positions[3 * v] * 0.37f - float(v % 7);
  write_mesh(dir.file("v.drc"), m);
  const Mesh back = read_mesh(dir.file("v.drc"));
  ASSERT_EQ(back.values.size(), back.vertex_count());
  const std::vector<std::int64_t> match = match_vertices(m, back.positions, half_step(m, 16) * (1 + 1e-4) + 1e-6);
  std::size_t wrong = 0;
  for (std::size_t d = 0; d < match.size(); ++d) wrong += match[d] < 0 || back.values[d] != m.values[std::size_t(match[d])];
  EXPECT_EQ(wrong, 0u);
}

TEST(Draco, SinkEqualsWholeMeshWrite) {
  test::TempDir dir;
  const test::PiecedMesh pieced = test::cut_into_pieces(sphere_mesh(), 6);
  test::stream_to(*mesh_file_sink(dir.file("streamed.drc"), MeshWriteOptions{14}), pieced);
  write_mesh(dir.file("whole.drc"), pieced.mesh, MeshWriteOptions{14});
  EXPECT_TRUE(test::read_file(dir.file("streamed.drc")) == test::read_file(dir.file("whole.drc")));
}

TEST(Draco, BadBitsAreRefused) {
  test::TempDir dir;
  const Mesh m = sphere_mesh(false, false);
  for (const int bits : {0, -3, 31}) {
    EXPECT_THAT(error_of([&] { write_mesh(dir.file("m.drc"), m, MeshWriteOptions{bits}); }, ErrorCode::InvalidArgument),
                HasSubstr(dir.file("m.drc") + ": Draco position bits must be 1 to 30, not " + std::to_string(bits)));
    error_of([&] { mesh_file_sink(dir.file("m.drc"), MeshWriteOptions{bits}); }, ErrorCode::InvalidArgument);
  }
  write_mesh(dir.file("m.ply"), m, MeshWriteOptions{0});  // only .drc uses the bits
  EXPECT_EQ(test::list_dir(dir.path()).size(), 1u);
}

TEST(Draco, CorruptFilesAreInvalidInput) {
  test::TempDir dir;
  const Mesh m = sphere_mesh();
  write_mesh(dir.file("m.drc"), m);
  const std::string bytes = test::read_file(dir.file("m.drc"));
  std::vector<std::size_t> lengths = {0, 1, 4, 5, 8, 11, 16, 32, 64, 100, 1000};
  for (std::size_t k = 1; k < 16; ++k) lengths.push_back(bytes.size() * k / 16);
  lengths.push_back(bytes.size() - 1);
  for (const std::size_t n : lengths) {
    SCOPED_TRACE(n);
    test::write_file(dir.file("cut.drc"), bytes.substr(0, n));
    EXPECT_THAT(error_of([&] { read_mesh(dir.file("cut.drc")); }, ErrorCode::InvalidInput),
                HasSubstr(dir.file("cut.drc") + ": "));
  }
  test::write_file(dir.file("ply.drc"), test::read_file(dir.file("m.drc")).replace(0, 5, "ply\nx"));
  EXPECT_THAT(error_of([&] { read_mesh(dir.file("ply.drc")); }, ErrorCode::InvalidInput), HasSubstr("not a Draco file"));
}

// A point cloud has no triangles, and Draco sizes its point-cloud buffers by counts it
// does not check (corpus/drc/crash_point_cloud_claiming_1GB.drc): refused.
TEST(Draco, PointCloudsAreRefused) {
  test::TempDir dir;
  draco::PointCloudBuilder builder;
  builder.Start(3);
  const int position = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  for (int p = 0; p < 3; ++p) builder.SetAttributeValueForPoint(position, draco::PointIndex(p), xyz + 3 * p);
  const std::unique_ptr<draco::PointCloud> cloud = builder.Finalize(false);
  ASSERT_TRUE(cloud);
  draco::Encoder encoder;
  draco::EncoderBuffer buffer;
  ASSERT_TRUE(encoder.EncodePointCloudToBuffer(*cloud, &buffer).ok());
  test::write_file(dir.file("cloud.drc"), std::string(buffer.data(), buffer.size()));
  EXPECT_EQ(error_of([&] { read_mesh(dir.file("cloud.drc")); }, ErrorCode::InvalidInput),
            dir.file("cloud.drc") + ": a Draco point cloud, not a triangle mesh (not read)");
}

// The counts read before decoding are Draco's own: every mesh encoding and traversal,
// with metadata (the face groups' name) and without.
TEST(Draco, DeclaredCountsAreWhatDracoDecodes) {
  test::TempDir dir;
  write_mesh(dir.file("m.drc"), sphere_mesh());
  const std::string ours = test::read_file(dir.file("m.drc"));
  draco::DecoderBuffer in;
  in.Init(ours.data(), ours.size());
  const std::unique_ptr<draco::Mesh> mesh = draco::Decoder().DecodeMeshFromBuffer(&in).value();
  ASSERT_GT(mesh->num_faces(), 10000u);
  ASSERT_NE(mesh->GetMetadata(), nullptr);
  for (const int method : {draco::MESH_SEQUENTIAL_ENCODING, draco::MESH_EDGEBREAKER_ENCODING})
    for (const int speed : {0, 5, 10}) {  // speed 0: Edgebreaker's valence traversal
      SCOPED_TRACE(std::to_string(method) + " speed " + std::to_string(speed));
      draco::Encoder encoder;
      encoder.SetEncodingMethod(method);
      encoder.SetSpeedOptions(speed, speed);
      encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
      draco::EncoderBuffer out;
      ASSERT_TRUE(encoder.EncodeMeshToBuffer(*mesh, &out).ok());
      const std::string bytes(out.data(), out.size());
      const io::DracoCounts counts = io::draco_mesh_counts("m.drc", bytes);
      draco::DecoderBuffer again;
      again.Init(bytes.data(), bytes.size());
      const std::unique_ptr<draco::Mesh> decoded = draco::Decoder().DecodeMeshFromBuffer(&again).value();
      EXPECT_EQ(counts.edgebreaker, method == draco::MESH_EDGEBREAKER_ENCODING);
      EXPECT_EQ(counts.faces, decoded->num_faces());
      if (!counts.edgebreaker) EXPECT_EQ(counts.vertices, decoded->num_points());
      // Edgebreaker: the encoded vertices plus split symbols bound the corner table's
      // vertices, which hold the distinct positions (attribute seams add points, not
      // positions; our files have none, face groups being metadata).
      const draco::PointAttribute* position = decoded->GetNamedAttribute(draco::GeometryAttribute::POSITION);
      ASSERT_NE(position, nullptr);
      EXPECT_LE(position->size(), counts.vertices);
      EXPECT_LE(counts.vertices, 3 * counts.faces);
    }
  // Our own files, the empty one too.
  EXPECT_EQ(io::draco_mesh_counts("m.drc", ours).faces, mesh->num_faces());
  write_mesh(dir.file("e.drc"), Mesh{});
  EXPECT_EQ(io::draco_mesh_counts("e.drc", test::read_file(dir.file("e.drc"))).faces, 0u);
}

// Counts no data could back, and bitstreams before 2.2, are refused before Draco
// allocates for them.
TEST(Draco, CountsBeyondTheFileAreRefused) {
  test::TempDir dir;
  // Header (2.2, mesh, Edgebreaker, no flags), standard traversal, 1000 vertices,
  // 100000 faces, no attribute data, one symbol, no split symbol.
  const std::string claim = std::string("DRACO\x02\x02\x01\x01\x00\x00", 11) + std::string("\x00\xe8\x07\xa0\x8d\x06\x00\x01\x00", 9);
  test::write_file(dir.file("claim.drc"), claim);
  EXPECT_EQ(error_of([&] { read_mesh(dir.file("claim.drc")); }, ErrorCode::InvalidInput),
            dir.file("claim.drc") + ": corrupt Draco mesh: it claims 100000 faces and 1000 vertices in 20 bytes");
  write_mesh(dir.file("m.drc"), sphere_mesh());
  std::string old = test::read_file(dir.file("m.drc"));
  old[5] = 1;  // bitstream 1.2
  test::write_file(dir.file("old.drc"), old);
  EXPECT_EQ(error_of([&] { read_mesh(dir.file("old.drc")); }, ErrorCode::InvalidInput),
            dir.file("old.drc") + ": Draco bitstream 1.2 is not read (only 2.2, which Draco writes since 1.3)");
}

}  // namespace
}  // namespace eg
