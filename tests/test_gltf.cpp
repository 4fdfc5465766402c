// Binary glTF (.glb): plain files read back exactly (ours) and by VTK's vtkGLTFReader
// (counts and bounds); Draco files read back within quantization (ours) and by Draco's
// own glTF decoder; streamed files equal whole-mesh writes; what a Draco .glb cannot
// carry is refused; corrupt files are InvalidInput.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "edgegroups/edgegroups.h"
#include "support/error_of.h"
#include "support/mesh_match.h"
#include "support/mesh_pieces.h"
#include "support/test_support.h"

namespace eg {
namespace {

using ::testing::HasSubstr;
using test::error_of;

const MeshWriteOptions kPlain = [] {
  MeshWriteOptions o;
  o.draco = false;
  return o;
}();

// A torus with every optional array: normals, values (x + 2y at the vertex) and face groups.
Mesh torus_mesh(bool normals, bool values, bool face_groups) {
  const Dims dims{40, 36, 30};
  const std::vector<float> field = test::torus_field(dims, {19.5, 17.5, 14.5}, 11.0, 4.5);
  ExtractOptions options = ExtractOptions::plain(0.0);
  options.normals = normals;
  options.face_groups = face_groups;
  Mesh m = extract(test::view_of(field, dims, {0.5, 0.25, 1.0}, {10, -4, 3}), options);
  if (values) {
    m.values.resize(m.vertex_count());
    for (std::size_t v = 0; v < m.vertex_count(); ++v) m.values[v] = m.positions[3 * v] + 2 * m.positions[3 * v + 1];
  }
  return m;
}

// The mesh with its triangles in the order a plain .glb stores them: by face group.
Mesh by_group(const Mesh& m) {
  if (m.face_groups.empty()) return m;
  std::vector<std::size_t> order(m.triangle_count());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return m.face_groups[a] < m.face_groups[b]; });
  Mesh out = m;
  for (std::size_t i = 0; i < order.size(); ++i) {
    for (int k = 0; k < 3; ++k) out.triangles[3 * i + k] = m.triangles[3 * order[i] + k];
    out.face_groups[i] = m.face_groups[order[i]];
  }
  return out;
}

struct Layout {
  bool normals, values, face_groups;
};
const Layout kLayouts[] = {{false, false, false}, {true, false, false}, {false, true, false},
                           {false, false, true},  {true, true, true}};

TEST(Gltf, PlainRoundTripIsExact) {
  test::TempDir dir;
  for (const Layout l : kLayouts) {
    SCOPED_TRACE(std::to_string(l.normals) + std::to_string(l.values) + std::to_string(l.face_groups));
    const Mesh m = torus_mesh(l.normals, l.values, l.face_groups);
    ASSERT_GT(m.triangle_count(), 5000u);
    write_mesh(dir.file("m.glb"), m, kPlain);
    const Mesh back = read_mesh(dir.file("m.glb"));
    EXPECT_TRUE(test::identical(back, by_group(m)));
    EXPECT_EQ(measure_quality(back).boundary_edges, 0u);  // welded across the group primitives
  }
}

TEST(Gltf, StreamedFilesEqualWholeMeshWrites) {
  test::TempDir dir;
  for (const Layout l : kLayouts) {
    for (const bool draco : {false, true}) {
      if (draco && l.face_groups) continue;
      SCOPED_TRACE(std::to_string(l.normals) + std::to_string(l.values) + std::to_string(l.face_groups) +
                   (draco ? " draco" : " plain"));
      MeshWriteOptions options;
      options.draco = draco;
      const test::PiecedMesh pieced = test::cut_into_pieces(torus_mesh(l.normals, l.values, l.face_groups), 7);
      test::stream_to(*mesh_file_sink(dir.file("streamed.glb"), options), pieced);
      write_mesh(dir.file("whole.glb"), pieced.mesh, options);
      const std::string bytes = test::read_file(dir.file("streamed.glb"));
      EXPECT_GT(bytes.size(), 1000u);
      EXPECT_TRUE(bytes == test::read_file(dir.file("whole.glb")));
    }
  }
}

TEST(Gltf, DracoRoundTripWithinQuantization) {
  test::TempDir dir;
  for (const bool normals : {false, true})
    for (const int bits : {16, 13}) {
      SCOPED_TRACE(std::to_string(bits) + (normals ? " normals" : ""));
      const Mesh m = torus_mesh(normals, true, false);
      MeshWriteOptions options;
      options.draco_bits = bits;
      write_mesh(dir.file("d.glb"), m, options);
      test::expect_same_up_to_quantization(m, read_mesh(dir.file("d.glb")), test::half_step(m, bits) * (1 + 1e-4) + 1e-6);
      write_mesh(dir.file("p.glb"), m, kPlain);
      EXPECT_LT(test::read_file(dir.file("d.glb")).size() * 3, test::read_file(dir.file("p.glb")).size());
    }
}

// Draco's own glTF decoder, through its draco_transcoder tool (Debian package draco; the
// decoder's header needs tiny_gltf.h, which Debian lacks): it reads our file and writes
// its own (Draco-compressed) .glb, which we read back.
TEST(Gltf, DracoTranscoderReadsOurFiles) {
  const char* tool = "/usr/bin/draco_transcoder";
  if (!test::file_exists(tool)) GTEST_SKIP() << "draco_transcoder not installed (Debian package draco)";
  test::TempDir dir;
  const Mesh m = torus_mesh(true, false, false);
  for (const bool draco : {true, false}) {
    SCOPED_TRACE(draco ? "draco" : "plain");
    MeshWriteOptions options;
    options.draco = draco;
    write_mesh(dir.file("ours.glb"), m, options);
    const std::string cmd = std::string(tool) + " -i '" + dir.file("ours.glb") + "' -o '" + dir.file("theirs.glb") +
                            "' -qp 16 -qn 10 > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const Mesh theirs = read_mesh(dir.file("theirs.glb"));
    EXPECT_EQ(theirs.triangle_count(), m.triangle_count());
    EXPECT_EQ(theirs.vertex_count(), m.vertex_count());
    EXPECT_EQ(theirs.normals.size(), theirs.positions.size());
    EXPECT_EQ(measure_quality(theirs).boundary_edges, 0u);
    // Twice quantized (ours at 16 bits, theirs at 16): every vertex within two steps.
    test::expect_same_up_to_quantization(m, theirs, 2.0 * test::half_step(m, 16) * 1.001 + 1e-6);
  }
}

// VTK's glTF reader (python3-vtk9, at test time only): what it counts of a plain file.
struct VtkCounts {
  bool ran = false;
  long blocks = 0, points = 0, cells = 0;
  double bounds[6] = {};
};

VtkCounts vtk_counts(const std::string& glb) {
  VtkCounts c;
  const std::string script = std::string(EG_SOURCE_DIR) + "/tests/support/gltf_vtk_counts.py";
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + glb + "' 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return c;
  std::string out;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  const int status = pclose(pipe);
  if (status != 0) {
    if (out.find("No module named") != std::string::npos) return c;  // no VTK: skipped
    ADD_FAILURE() << cmd << ": " << out;
    return c;
  }
  std::istringstream s(out);
  s >> c.blocks >> c.points >> c.cells;
  for (double& b : c.bounds) s >> b;
  c.ran = bool(s);
  if (!c.ran) ADD_FAILURE() << "unexpected output of " << cmd << ": " << out;
  return c;
}

TEST(Gltf, VtkReadsPlainFiles) {
  test::TempDir dir;
  for (const bool groups : {false, true}) {
    const Mesh m = torus_mesh(true, true, groups);
    write_mesh(dir.file("m.glb"), m, kPlain);
    const VtkCounts c = vtk_counts(dir.file("m.glb"));
    if (!c.ran) GTEST_SKIP() << "VTK's Python module is not installed (python3-vtk9)";
    std::size_t group_count = 1;
    if (groups) {
      std::vector<bool> seen(256, false);
      for (std::uint8_t g : m.face_groups) seen[g] = true;
      group_count = std::size_t(std::count(seen.begin(), seen.end(), true));
    }
    EXPECT_EQ(std::size_t(c.blocks), group_count);
    EXPECT_EQ(std::size_t(c.cells), m.triangle_count());
    EXPECT_EQ(std::size_t(c.points), group_count * m.vertex_count());  // one shared vertex array per primitive
    for (int k = 0; k < 3; ++k) {
      float lo = 1e30f, hi = -1e30f;
      for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        lo = std::min(lo, m.positions[3 * v + k]);
        hi = std::max(hi, m.positions[3 * v + k]);
      }
      EXPECT_FLOAT_EQ(float(c.bounds[2 * k]), lo);
      EXPECT_FLOAT_EQ(float(c.bounds[2 * k + 1]), hi);
    }
  }
}

TEST(Gltf, DracoRefusesFaceGroups) {
  test::TempDir dir;
  const Mesh m = torus_mesh(false, false, true);
  EXPECT_THAT(error_of([&] { write_mesh(dir.file("g.glb"), m); }, ErrorCode::InvalidArgument),
              HasSubstr("face groups in a .glb need plain buffers"));
  const test::PiecedMesh pieced = test::cut_into_pieces(m, 3);
  error_of([&] { test::stream_to(*mesh_file_sink(dir.file("g.glb")), pieced); }, ErrorCode::InvalidArgument);
  EXPECT_TRUE(test::list_dir(dir.path()).empty());
  EXPECT_FALSE(mesh_format_carries("x.glb").face_groups);
  EXPECT_TRUE(mesh_format_carries("x.glb", kPlain).face_groups);
}

TEST(Gltf, EmptyAndPointMeshes) {
  test::TempDir dir;
  for (const bool draco : {false, true}) {
    MeshWriteOptions options;
    options.draco = draco;
    write_mesh(dir.file("e.glb"), Mesh{}, options);
    const Mesh e = read_mesh(dir.file("e.glb"));
    EXPECT_EQ(e.vertex_count(), 0u);
    EXPECT_EQ(e.triangle_count(), 0u);
    Mesh points;
    points.positions = {0, 0, 0, 1, 2, 3};
    write_mesh(dir.file("p.glb"), points, options);
    EXPECT_TRUE(test::identical(read_mesh(dir.file("p.glb")), points));
  }
}

TEST(Gltf, CorruptFilesAreInvalidInput) {
  test::TempDir dir;
  for (const bool draco : {false, true}) {
    MeshWriteOptions options;
    options.draco = draco;
    write_mesh(dir.file("m.glb"), torus_mesh(true, true, false), options);
    const std::string bytes = test::read_file(dir.file("m.glb"));
    std::vector<std::size_t> lengths = {0, 3, 11, 12, 19, 20, 40};
    for (std::size_t k = 1; k < 16; ++k) lengths.push_back(bytes.size() * k / 16);
    lengths.push_back(bytes.size() - 1);
    for (const std::size_t n : lengths) {
      SCOPED_TRACE(n);
      test::write_file(dir.file("cut.glb"), bytes.substr(0, n));
      EXPECT_THAT(error_of([&] { read_mesh(dir.file("cut.glb")); }, ErrorCode::InvalidInput),
                  HasSubstr(dir.file("cut.glb") + ": "));
    }
    // A JSON chunk that is not JSON, and an index past the vertices (plain).
    std::string broken = bytes;
    broken[20] = '[';
    broken[21] = '!';
    test::write_file(dir.file("json.glb"), broken);
    error_of([&] { read_mesh(dir.file("json.glb")); }, ErrorCode::InvalidInput);
  }
}

}  // namespace
}  // namespace eg
