// Mesh files: round trips of each format, reading other tools' variants, malformed input,
// and the all-or-nothing writes of io/atomic_file.
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"
#include "io/atomic_file.h"
#include "support/error_of.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using test::error_of;
using ::testing::UnorderedElementsAre;

// An n x n grid of quads (two triangles each) on a bumpy surface, vertices numbered in
// order of first use by the triangles (so an STL round trip, which numbers by first
// appearance, gives back the same mesh). Coordinates are "awkward" floats.
Mesh grid_mesh(int n, bool normals = false) {
  Mesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-1e-3f, 1e-3f);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      m.positions.insert(m.positions.end(), {i * 0.1f + jitter(rng), j * 0.3f - 7.77f, std::sin(i * 0.37f) * 1e3f + jitter(rng)});
      if (normals) m.normals.insert(m.normals.end(), {0.6f, 0.0f, -0.8f + jitter(rng)});
    }
  const auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Renumbers vertices by first use, as the STL reader does.
Mesh by_first_use(const Mesh& m) {
  Mesh out;
  std::vector<std::int64_t> id(m.vertex_count(), -1);
  for (std::uint32_t v : m.triangles) {
    if (id[v] < 0) {
      id[v] = static_cast<std::int64_t>(out.vertex_count());
      out.positions.insert(out.positions.end(), m.positions.begin() + 3 * v, m.positions.begin() + 3 * v + 3);
    }
    out.triangles.push_back(static_cast<std::uint32_t>(id[v]));
  }
  return out;
}

// Bitwise equality: "exact" means every bit, not just ==.
bool same_bits(const Buffer<float>& a, const Buffer<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

void expect_same_mesh(const Mesh& expected, const Mesh& actual) {
  EXPECT_TRUE(same_bits(expected.positions, actual.positions));
  EXPECT_TRUE(same_bits(expected.normals, actual.normals));
  EXPECT_TRUE(expected.triangles == actual.triangles);
}

// A big-endian PLY body value.
void put_be(std::string& s, const void* value, std::size_t size) {
  const auto* b = static_cast<const char*>(value);
  for (std::size_t i = size; i-- > 0;) s.push_back(b[i]);
}

// ---- round trips ---------------------------------------------------------------------------
TEST(MeshIo, PlyRoundTripIsExact) {
  test::TempDir dir;
  for (const bool normals : {false, true}) {
    const Mesh m = grid_mesh(20, normals);
    write_mesh(dir.file("m.ply"), m);
    expect_same_mesh(m, read_mesh(dir.file("m.ply")));
  }
}

TEST(MeshIo, PlyHeaderIsStandard) {
  test::TempDir dir;
  write_mesh(dir.file("m.ply"), grid_mesh(2, true));
  std::string bytes = test::read_file(dir.file("m.ply"));
  // The comment is padded with spaces, so that every header has one length (a streaming
  // writer patches the counts in place).
  const std::size_t padding = bytes.find(" \nelement vertex");
  ASSERT_NE(padding, std::string::npos);
  const std::size_t comment_end = bytes.find("edgegroups") + 10;
  bytes.erase(comment_end, padding + 1 - comment_end);
  EXPECT_EQ(bytes.substr(0, bytes.find("end_header\n") + 11),
            "ply\nformat binary_little_endian 1.0\ncomment written by edgegroups\nelement vertex 9\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\nelement face 8\n"
            "property list uchar uint vertex_indices\nend_header\n");
  // 9 vertices x 24 bytes + 8 faces x 13 bytes after the header.
  EXPECT_EQ(bytes.size() - (bytes.find("end_header\n") + 11), 9u * 24 + 8u * 13);
}

TEST(MeshIo, ObjRoundTripIsExact) {
  test::TempDir dir;
  for (const bool normals : {false, true}) {
    Mesh m = grid_mesh(20, normals);
    m.positions[0] = 1e-40f;  // a denormal
    m.positions[1] = -0.0f;
    m.positions[2] = 3.4028235e38f;
    write_mesh(dir.file("m.obj"), m);
    expect_same_mesh(m, read_mesh(dir.file("m.obj")));
  }
}

TEST(MeshIo, ObjLinesAreReadable) {
  test::TempDir dir;
  Mesh m;
  m.positions = {0, 0, 0, 1.5f, 0, 0, 0, 0.1f, 0};
  m.triangles = {0, 1, 2};
  write_mesh(dir.file("m.obj"), m);
  EXPECT_EQ(test::read_file(dir.file("m.obj")), "# written by edgegroups\nv 0 0 0\nv 1.5 0 0\nv 0 0.1 0\nf 1 2 3\n");
  m.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  write_mesh(dir.file("m.obj"), m);
  EXPECT_THAT(test::read_file(dir.file("m.obj")), HasSubstr("vn 0 0 1\nf 1//1 2//2 3//3\n"));
}

TEST(MeshIo, StlRoundTripWeldsCorners) {
  test::TempDir dir;
  const Mesh m = grid_mesh(20);
  write_mesh(dir.file("m.stl"), m);
  EXPECT_EQ(test::read_file(dir.file("m.stl")).size(), 84u + 50u * m.triangle_count());
  const Mesh back = read_mesh(dir.file("m.stl"));
  EXPECT_EQ(back.vertex_count(), m.vertex_count());  // welded: shared corners merged
  expect_same_mesh(by_first_use(m), back);
}

TEST(MeshIo, StlFacetNormalFollowsWinding) {
  test::TempDir dir;
  Mesh m;
  m.positions = {0, 0, 0, 2, 0, 0, 0, 3, 0};
  m.triangles = {0, 1, 2};
  write_mesh(dir.file("m.stl"), m);
  const std::string bytes = test::read_file(dir.file("m.stl"));
  float n[3];
  std::memcpy(n, bytes.data() + 84, sizeof n);
  EXPECT_EQ(n[0], 0.0f);
  EXPECT_EQ(n[1], 0.0f);
  EXPECT_EQ(n[2], 1.0f);
}

// Larger than one 4 MB block in every format, so the pipeline's ordering is exercised.
TEST(MeshIo, LargeMeshRoundTrips) {
  test::TempDir dir;
  const Mesh m = grid_mesh(400, true);  // 320k triangles
  for (const char* name : {"m.ply", "m.obj"}) {
    write_mesh(dir.file(name), m);
    expect_same_mesh(m, read_mesh(dir.file(name)));
  }
  Mesh plain = m;
  plain.normals.clear();
  write_mesh(dir.file("m.stl"), plain);
  expect_same_mesh(by_first_use(plain), read_mesh(dir.file("m.stl")));
}

TEST(MeshIo, EmptyMeshRoundTrips) {
  test::TempDir dir;
  for (const char* name : {"e.ply", "e.obj", "e.stl"}) {
    write_mesh(dir.file(name), Mesh{});
    const Mesh back = read_mesh(dir.file(name));
    EXPECT_EQ(back.vertex_count(), 0u) << name;
    EXPECT_EQ(back.triangle_count(), 0u) << name;
  }
}

TEST(MeshIo, OverwritesAnExistingFile) {
  test::TempDir dir;
  test::write_file(dir.file("m.ply"), "old contents");
  write_mesh(dir.file("m.ply"), grid_mesh(2));
  EXPECT_EQ(read_mesh(dir.file("m.ply")).triangle_count(), 8u);
  EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("m.ply"));
}

TEST(MeshIo, ExtensionIsCaseInsensitive) {
  test::TempDir dir;
  write_mesh(dir.file("M.PLY"), grid_mesh(2));
  EXPECT_EQ(read_mesh(dir.file("M.PLY")).triangle_count(), 8u);
}

// ---- reading other tools' files ----------------------------------------------------------
TEST(MeshIo, ReadsAsciiPlyWithExtraPropertiesAndPolygons) {
  test::TempDir dir;
  test::write_file(dir.file("a.ply"),
                   "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info nothing\r\n"
                   "element vertex 5\r\nproperty double x\r\nproperty uchar red\r\nproperty float y\r\n"
                   "property float z\r\nproperty list uchar int extra\r\n"
                   "element face 2\r\nproperty uchar flags\r\nproperty list uchar int vertex_indices\r\n"
                   "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\nend_header\r\n"
                   "0 255 0 0 0\r\n1 1 0 0 2 7 8\r\n1 2 1 0 0\r\n0 3 1 0 1 9\r\n0.5 4 2.5 -1e-3 0\r\n"
                   "9 4 0 1 2 3\r\n0 3 2 3 4\r\n"
                   "0 1\r\n");
  const Mesh m = read_mesh(dir.file("a.ply"));
  EXPECT_TRUE(same_bits(m.positions, Buffer<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5f, 2.5f, -1e-3f}));
  EXPECT_THAT(m.triangles, ElementsAre(0, 1, 2, 0, 2, 3, 2, 3, 4));  // the quad became a fan
  EXPECT_TRUE(m.normals.empty());
}

TEST(MeshIo, ReadsBigEndianPlyWithDoublesAndNormals) {
  test::TempDir dir;
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty short label\n"
      "element material 1\nproperty list ushort float values\n"
      "element face 1\nproperty list int ushort vertex_index\nend_header\n";
  const double p[3][3] = {{0.1, 0.2, 0.3}, {1, 0, 0}, {0, 1, -2.5}};
  for (const auto& v : p) {
    for (double x : v) put_be(s, &x, 8);
    const float n[3] = {0, 0, 1};
    for (float x : n) put_be(s, &x, 4);
    const std::int16_t label = -3;
    put_be(s, &label, 2);
  }
  const std::uint16_t values = 2;
  put_be(s, &values, 2);
  const float f[2] = {1, 2};
  for (float x : f) put_be(s, &x, 4);
  const std::int32_t corners = 3;
  put_be(s, &corners, 4);
  for (std::uint16_t i : {2, 1, 0}) put_be(s, &i, 2);
  test::write_file(dir.file("b.ply"), s);

  const Mesh m = read_mesh(dir.file("b.ply"));
  EXPECT_TRUE(same_bits(m.positions, Buffer<float>{0.1f, 0.2f, 0.3f, 1, 0, 0, 0, 1, -2.5f}));
  EXPECT_TRUE(same_bits(m.normals, Buffer<float>{0, 0, 1, 0, 0, 1, 0, 0, 1}));
  EXPECT_THAT(m.triangles, ElementsAre(2, 1, 0));
}

TEST(MeshIo, ReadsPointCloudPly) {
  test::TempDir dir;
  test::write_file(dir.file("p.ply"), "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                      "property float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n");
  const Mesh m = read_mesh(dir.file("p.ply"));
  EXPECT_EQ(m.vertex_count(), 2u);
  EXPECT_EQ(m.triangle_count(), 0u);
}

TEST(MeshIo, ReadsObjWithTexturesNormalsNegativeIndicesAndPolygons) {
  test::TempDir dir;
  test::write_file(dir.file("a.obj"),
                   "# a comment\nmtllib x.mtl\no thing\ng group\n"
                   "v 0 0 0\nv 1 0 0\nv 1 1 0 1.0\nv 0 1 0 0.5 0.5 0.5\n"
                   "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
                   "usemtl m\ns off\n"
                   "f 1/1/1 2/2/1 3/3/1 4/1/1\n"     // a quad: v/vt/vn
                   "v 2 0 0\n"
                   "f -4//-1 -1//-1 -3//-1\r\n"      // relative to what is defined so far
                   "l 1 2\n");
  const Mesh m = read_mesh(dir.file("a.obj"));
  EXPECT_EQ(m.vertex_count(), 5u);
  EXPECT_THAT(m.triangles, ElementsAre(0, 1, 2, 0, 2, 3, 1, 4, 2));
  ASSERT_EQ(m.normals.size(), 15u);
  EXPECT_EQ(m.normals[14], 1.0f);
}

TEST(MeshIo, ObjWithoutNormalsOnEveryCornerHasNone) {
  test::TempDir dir;
  test::write_file(dir.file("a.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2 3/1\n");
  EXPECT_TRUE(read_mesh(dir.file("a.obj")).normals.empty());
}

TEST(MeshIo, ReadsAsciiStl) {
  test::TempDir dir;
  test::write_file(dir.file("a.stl"),
                   "solid square\n"
                   "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n"
                   "      vertex 1 1 0\n    endloop\n  endfacet\n"
                   "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 1 0\n"
                   "      vertex -0 1 0\n    endloop\n  endfacet\n"
                   "endsolid square\n");
  const Mesh m = read_mesh(dir.file("a.stl"));
  EXPECT_EQ(m.vertex_count(), 4u);
  EXPECT_THAT(m.triangles, ElementsAre(0, 1, 2, 0, 2, 3));
}

TEST(MeshIo, BinaryStlWhoseHeaderSaysSolid) {
  test::TempDir dir;
  write_mesh(dir.file("m.stl"), grid_mesh(3));
  std::string bytes = test::read_file(dir.file("m.stl"));
  bytes.replace(0, 5, "solid");
  test::write_file(dir.file("m.stl"), bytes);
  EXPECT_EQ(read_mesh(dir.file("m.stl")).triangle_count(), 18u);
}

// ---- malformed input ------------------------------------------------------------------------
std::string read_error(const std::string& path, const std::string& bytes) {
  test::write_file(path, bytes);
  return error_of([&] { read_mesh(path); }, ErrorCode::InvalidInput);
}

const char* const kPlyHead = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

TEST(MeshIo, MalformedPly) {
  test::TempDir dir;
  const std::string p = dir.file("bad.ply");
  EXPECT_THAT(read_error(p, "PLY\n"), HasSubstr(p + ": not a PLY file"));
  EXPECT_THAT(read_error(p, "ply\nformat ascii 1.0\nelement vertex 1\n"), HasSubstr("no end_header"));
  EXPECT_THAT(read_error(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n"),
              HasSubstr("unknown property type 'quad'"));
  EXPECT_THAT(read_error(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n"),
              HasSubstr("lacks x, y or z"));
  EXPECT_THAT(read_error(p, "ply\nformat ascii 1.0\nend_header\n"), HasSubstr("no vertex element"));
  EXPECT_THAT(read_error(p, std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
              HasSubstr("vertex index 3 out of range (the file has 3 vertices)"));
  EXPECT_THAT(read_error(p, std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"), HasSubstr("vertex index -1"));
  EXPECT_THAT(read_error(p, std::string(kPlyHead) + "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n"),
              HasSubstr("element 'vertex' record 1 of 3: bad number 'zero'"));
  EXPECT_THAT(read_error(p, std::string(kPlyHead) + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n"), HasSubstr("truncated"));
}

TEST(MeshIo, TruncatedBinaryPly) {
  test::TempDir dir;
  write_mesh(dir.file("m.ply"), grid_mesh(4));
  const std::string bytes = test::read_file(dir.file("m.ply"));
  const std::string p = dir.file("cut.ply");
  for (const std::size_t cut : {std::size_t{1}, std::size_t{13}, std::size_t{200}})
    EXPECT_THAT(read_error(p, bytes.substr(0, bytes.size() - cut)), HasSubstr("truncated")) << cut;
  // A count larger than the file can hold is rejected before allocating for it.
  std::string huge = bytes;
  huge.replace(huge.find("vertex 25"), 9, "vertex 999999999999");
  EXPECT_THAT(read_error(p, huge), HasSubstr("shorter than its header declares (999999999999 vertex records"));
}

TEST(MeshIo, MalformedObj) {
  test::TempDir dir;
  const std::string p = dir.file("bad.obj");
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0\n"), HasSubstr(p + ": line 2: vertex needs 3 coordinates"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 x\n"), HasSubstr("line 2: bad number 'x'"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
              HasSubstr(p + ": line 4: vertex index 4 out of range (3 defined so far)"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), HasSubstr("line 4: bad vertex index 0 in '0' (indices start at 1)"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n"), HasSubstr("vertex index -4 out of range"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nf 1 2\n"), HasSubstr("face needs at least 3 vertices"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n"), HasSubstr("line 4: bad face corner '3x'"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a\n"), HasSubstr("line 4: bad vertex index 'a'"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3//\n"), HasSubstr("bad normal index in '3//'"));
  EXPECT_THAT(read_error(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//2 2//1 3//1\nvn 0 0 1\n"), HasSubstr("normal index 2"));
}

TEST(MeshIo, MalformedStl) {
  test::TempDir dir;
  write_mesh(dir.file("m.stl"), grid_mesh(3));
  const std::string bytes = test::read_file(dir.file("m.stl"));
  const std::string p = dir.file("bad.stl");
  EXPECT_THAT(read_error(p, bytes.substr(0, bytes.size() - 10)), HasSubstr(p + ": truncated binary STL: 18 facets"));
  EXPECT_THAT(read_error(p, "abc"), HasSubstr("too short"));
  EXPECT_THAT(read_error(p, "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"),
              HasSubstr("line 6: the file ends where 'vertex' belongs"));
  EXPECT_THAT(read_error(p, "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n"),
              HasSubstr("line 6: expected 'vertex', got 'endloop'"));
  EXPECT_THAT(read_error(p, "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\n"
                            "endloop\nendfacet\n"),
              HasSubstr("the file ends inside a solid"));
  EXPECT_THAT(read_error(p, "solid x\nfacet\nvertex 0 0 0\n"), HasSubstr("line 3: expected 'normal', got 'vertex'"));
  EXPECT_THAT(read_error(p, "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 z 0\n"),
              HasSubstr("line 5: bad number 'z'"));
  EXPECT_THAT(read_error(p, "solid x\nendsolid x\ngarbage\n"), HasSubstr("line 3: expected 'solid', got 'garbage'"));
  // A binary file longer than its facet count says.
  EXPECT_THAT(read_error(p, bytes + "xx"), HasSubstr("declares 18 facets"));
}

TEST(MeshIo, UnknownExtensionNamesIt) {
  test::TempDir dir;
  EXPECT_THAT(error_of([&] { write_mesh(dir.file("m.xyz"), grid_mesh(1)); }, ErrorCode::InvalidArgument),
              HasSubstr("unknown mesh format '.xyz'"));
  EXPECT_THAT(error_of([&] { read_mesh(dir.file("m.vtk")); }, ErrorCode::InvalidArgument), HasSubstr("'.vtk'"));
  EXPECT_THAT(error_of([&] { write_mesh(dir.file("mesh"), grid_mesh(1)); }, ErrorCode::InvalidArgument),
              HasSubstr("has no extension"));
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

TEST(MeshIo, MissingFileIsAnIoError) {
  test::TempDir dir;
  EXPECT_EQ(error_of([&] { read_mesh(dir.file("none.ply")); }, ErrorCode::IoError),
            "cannot read " + dir.file("none.ply") + ": no such file");
  EXPECT_THAT(error_of([&] { read_mesh(dir.path() + "/.ply"); }, ErrorCode::IoError), HasSubstr("no such file"));
}

TEST(MeshIo, InvalidMeshIsRefusedBeforeWriting) {
  test::TempDir dir;
  Mesh m = grid_mesh(1);
  m.triangles[4] = 99;
  EXPECT_THAT(error_of([&] { write_mesh(dir.file("m.ply"), m); }, ErrorCode::InvalidArgument), HasSubstr("vertex 99"));
  m = grid_mesh(1);
  m.normals = {1, 2, 3};
  EXPECT_THAT(error_of([&] { write_mesh(dir.file("m.ply"), m); }, ErrorCode::InvalidArgument), HasSubstr("normals"));
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

// ---- failed writes leave nothing behind -----------------------------------------------------
TEST(MeshIo, WriteIntoMissingDirectory) {
  test::TempDir dir;
  const std::string p = dir.file("missing/x.ply");
  EXPECT_EQ(error_of([&] { write_mesh(p, grid_mesh(2)); }, ErrorCode::IoError),
            "cannot write " + p + ": directory does not exist");
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

TEST(MeshIo, WriteBelowAFile) {
  test::TempDir dir;
  test::write_file(dir.file("plain"), "x");
  const std::string p = dir.file("plain/x.ply");
  EXPECT_EQ(error_of([&] { write_mesh(p, grid_mesh(2)); }, ErrorCode::IoError),
            "cannot write " + p + ": " + dir.file("plain") + " is not a directory");
  EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("plain"));
}

TEST(MeshIo, WriteIntoUnwritableDirectory) {
  // Root ignores permission bits, so as root use a directory the kernel refuses (/sys).
  if (::geteuid() == 0) {
    const std::string msg = error_of([] { write_mesh("/sys/x.ply", grid_mesh(2)); }, ErrorCode::IoError);
    EXPECT_THAT(msg, HasSubstr("cannot write /sys/x.ply: "));
    EXPECT_THAT(msg, ::testing::AnyOf(HasSubstr("permission denied"), HasSubstr("read-only file system")));
    EXPECT_FALSE(test::file_exists("/sys/x.ply"));
    EXPECT_THAT(error_of([] { write_mesh("/proc/x.obj", grid_mesh(2)); }, ErrorCode::IoError),
                HasSubstr("cannot write /proc/x.obj: cannot create files in /proc"));
  } else {
    test::TempDir dir;
    ASSERT_EQ(::chmod(dir.path().c_str(), 0555), 0);
    EXPECT_EQ(error_of([&] { write_mesh(dir.file("x.ply"), grid_mesh(2)); }, ErrorCode::IoError),
              "cannot write " + dir.file("x.ply") + ": permission denied");
    EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
  }
}

TEST(MeshIo, WriteOverADirectory) {
  test::TempDir dir;
  ASSERT_EQ(::mkdir(dir.file("d.ply").c_str(), 0755), 0);
  EXPECT_EQ(error_of([&] { write_mesh(dir.file("d.ply"), grid_mesh(2)); }, ErrorCode::IoError),
            "cannot write " + dir.file("d.ply") + ": is a directory");
  EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("d.ply"));
}

// A write that fails half way (here: the file size limit, as a full disk would) throws
// and removes the partial temporary file.
TEST(MeshIo, FailedWriteLeavesNoFile) {
  test::TempDir dir;
  const Mesh m = grid_mesh(300);  // ~2.3 MB as PLY
  rlimit old;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto* old_handler = std::signal(SIGXFSZ, SIG_IGN);  // get EFBIG instead of being killed
  rlimit small = old;
  small.rlim_cur = 1 << 20;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string msg;
  for (const char* name : {"m.ply", "m.obj", "m.stl"})
    msg += error_of([&] { write_mesh(dir.file(name), m); }, ErrorCode::IoError) + "\n";
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(msg, "cannot write " + dir.file("m.ply") + ": file too large\ncannot write " + dir.file("m.obj") +
                     ": file too large\ncannot write " + dir.file("m.stl") + ": file too large\n");
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
}

// ---- AtomicFile itself ------------------------------------------------------------------------
TEST(AtomicFile, NothingAppearsUntilCommit) {
  test::TempDir dir;
  {
    io::AtomicFile f(dir.file("a.json"));
    f.write("hello ");
    EXPECT_FALSE(test::file_exists(dir.file("a.json")));
    EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());  // an O_TMPFILE temporary has no name
  }
  EXPECT_THAT(test::list_dir(dir.path()), IsEmpty());
  {
    io::AtomicFile f(dir.file("a.json"));
    f.write("hello ");
    f.write(std::string(100000, 'x'));
    f.commit();
  }
  EXPECT_EQ(test::read_file(dir.file("a.json")), "hello " + std::string(100000, 'x'));
  EXPECT_THAT(test::list_dir(dir.path()), ElementsAre("a.json"));
}

TEST(AtomicFile, RelativePathInTheCurrentDirectory) {
  test::TempDir dir;
  char old[4096];
  ASSERT_NE(::getcwd(old, sizeof old), nullptr);
  ASSERT_EQ(::chdir(dir.path().c_str()), 0);
  {
    io::AtomicFile f("rel.txt");
    f.write("x");
    f.commit();
  }
  ASSERT_EQ(::chdir(old), 0);
  EXPECT_EQ(test::read_file(dir.file("rel.txt")), "x");
}

TEST(AtomicFile, CommitTwiceIsABug) {
  test::TempDir dir;
  io::AtomicFile f(dir.file("a"));
  f.commit();
  EXPECT_THAT(error_of([&] { f.commit(); }, ErrorCode::Internal), HasSubstr("twice"));
  EXPECT_THAT(error_of([&] { f.write("x"); }, ErrorCode::Internal), HasSubstr("after commit"));
}

}  // namespace
}  // namespace eg
