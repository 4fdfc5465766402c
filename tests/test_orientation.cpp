// Oriented volumes (engine/orientation.h): a direction matrix moves the mesh the kernels
// make in the axis-aligned frame to world space, with normals along the moved gradient
// and the winding reversed under a mirror, so triangles still face decreasing values;
// NRRD files written by teem's unu and MetaImage files written by VTK are placed where
// those tools place their samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "engine/isovalue_error.h"
#include "engine/orientation.h"
#include "support/test_support.h"

namespace eg::test {
namespace {

// A ball off the volume's centre (so that flips move it), bright inside, as uint8.
constexpr Dims kDims{20, 16, 12};
std::string ball_bytes() {
  std::string bytes(std::size_t(kDims[0] * kDims[1] * kDims[2]), '\0');
  for (int z = 0; z < kDims[2]; ++z)
    for (int y = 0; y < kDims[1]; ++y)
      for (int x = 0; x < kDims[0]; ++x) {
        const double r = std::sqrt((x - 6.3) * (x - 6.3) + (y - 9.1) * (y - 9.1) + (z - 5.2) * (z - 5.2));
        bytes[std::size_t((z * kDims[1] + y) * kDims[0] + x)] = char(std::uint8_t(std::max(0.0, 250 - 50 * r)));
      }
  return bytes;
}

VolumeView view(const std::string& bytes, const Vec3& spacing, const Vec3& origin, const Mat3& d) {
  return VolumeView{bytes.data(), kDims, VoxelType::UInt8, spacing, origin, d};
}

Vec3 centroid_normal_dot(const Mesh& m, std::size_t t, const Vec3& centre, double* dot) {
  const float* p[3];
  for (int k = 0; k < 3; ++k) p[k] = &m.positions[3 * m.triangles[3 * t + k]];
  double u[3], v[3];
  Vec3 mid{};
  for (int a = 0; a < 3; ++a) {
    u[a] = p[1][a] - p[0][a];
    v[a] = p[2][a] - p[0][a];
    mid[a] = (p[0][a] + p[1][a] + p[2][a]) / 3;
  }
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  *dot = n[0] * (mid[0] - centre[0]) + n[1] * (mid[1] - centre[1]) + n[2] * (mid[2] - centre[2]);
  return mid;
}

// Every triangle faces away from `centre` (a bright ball: decreasing values outward).
std::size_t inward_triangles(const Mesh& m, const Vec3& centre) {
  std::size_t inward = 0;
  for (std::size_t t = 0; t < m.triangle_count(); ++t) {
    double dot;
    centroid_normal_dot(m, t, centre, &dot);
    inward += dot <= 0;
  }
  return inward;
}

// world = origin + D (index * spacing)
Vec3 world(const Vec3& index, const Vec3& s, const Vec3& o, const Mat3& d) {
  Vec3 w;
  for (int r = 0; r < 3; ++r) w[r] = o[r] + d[3 * r] * index[0] * s[0] + d[3 * r + 1] * index[1] * s[1] + d[3 * r + 2] * index[2] * s[2];
  return w;
}

// The mesh of an oriented view is the axis-aligned mesh moved: same vertices mapped by
// origin + D (p - origin), the winding reversed exactly when det(D) < 0.
void expect_moved(const Mat3& d, bool mirror) {
  const std::string bytes = ball_bytes();
  const Vec3 s{0.7, 0.9, 1.3}, o{10, 20, 30};
  ExtractOptions options;
  options.isovalue = 100.5;
  options.normals = true;
  const Mesh frame = extract(view(bytes, s, o, kIdentity), options);
  const Mesh moved = extract(view(bytes, s, o, d), options);
  ASSERT_EQ(frame.positions.size(), moved.positions.size());
  ASSERT_EQ(frame.triangles.size(), moved.triangles.size());
  for (std::size_t v = 0; v < frame.vertex_count(); ++v) {
    const Vec3 p{frame.positions[3 * v] - o[0], frame.positions[3 * v + 1] - o[1], frame.positions[3 * v + 2] - o[2]};
    for (int r = 0; r < 3; ++r)
      ASSERT_NEAR(moved.positions[3 * v + r], o[r] + d[3 * r] * p[0] + d[3 * r + 1] * p[1] + d[3 * r + 2] * p[2], 1e-4);
    // Orthonormal D: normals rotate (and mirror) with the positions.
    for (int r = 0; r < 3; ++r)
      ASSERT_NEAR(moved.normals[3 * v + r],
                  d[3 * r] * frame.normals[3 * v] + d[3 * r + 1] * frame.normals[3 * v + 1] + d[3 * r + 2] * frame.normals[3 * v + 2],
                  1e-5);
  }
  for (std::size_t t = 0; t < frame.triangle_count(); ++t) {
    EXPECT_EQ(moved.triangles[3 * t], frame.triangles[3 * t]);
    EXPECT_EQ(moved.triangles[3 * t + 1], frame.triangles[3 * t + (mirror ? 2 : 1)]);
  }
  const Vec3 centre = world({6.3, 9.1, 5.2}, s, o, d);
  EXPECT_EQ(inward_triangles(moved, centre), 0u);
  // The isovalue error maps world back to index space: the same numbers.
  const IsovalueErrorReport a = isovalue_error(frame, view(bytes, s, o, kIdentity), 100.5);
  const IsovalueErrorReport b = isovalue_error(moved, view(bytes, s, o, d), 100.5);
  EXPECT_NEAR(a.min, b.min, 1e-3);
  EXPECT_NEAR(a.max, b.max, 1e-3);
  EXPECT_EQ(a.samples, b.samples);
}

TEST(Orientation, FlippedAxesMirrorTheMeshAndKeepItFacingOut) {
  expect_moved({-1, 0, 0, 0, 1, 0, 0, 0, 1}, true);
  expect_moved({-1, 0, 0, 0, -1, 0, 0, 0, 1}, false);
}

TEST(Orientation, PermutedAndRotatedAxes) {
  expect_moved({0, 1, 0, 1, 0, 0, 0, 0, 1}, true);  // x and y swapped: a mirror
  const double c = std::cos(0.3), s = std::sin(0.3);
  expect_moved({c, -s, 0, s, c, 0, 0, 0, 1}, false);
}

// Out of core, over caller memory: the same world-space mesh as extract().
TEST(Orientation, BrickedExtractionOfAnOrientedView) {
  const std::string bytes = ball_bytes();
  const Mat3 d{0, 1, 0, -1, 0, 0, 0, 0, -1};
  const VolumeView v = view(bytes, {0.5, 1, 2}, {3, 4, 5}, d);
  ExtractOptions options;
  options.isovalue = 100.5;
  const Mesh whole = extract(v, options);
  const Mesh bricked = extract_bricked(*view_source(v), options, BrickOptions{8, 0});
  ASSERT_EQ(whole.triangle_count(), bricked.triangle_count());
  ASSERT_EQ(whole.vertex_count(), bricked.vertex_count());
  auto sorted = [](const Mesh& m) {
    std::vector<std::array<float, 3>> p(m.vertex_count());
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
    std::sort(p.begin(), p.end());
    return p;
  };
  EXPECT_EQ(sorted(whole), sorted(bricked));
  const Vec3 centre = world({6.3, 9.1, 5.2}, {0.5, 1, 2}, {3, 4, 5}, d);
  EXPECT_EQ(inward_triangles(bricked, centre), 0u);
}

TEST(Orientation, PlacementsThatCannotBeWrittenAreRefused) {
  EXPECT_TRUE(placement_problem({4, 4, 4}, {1, 1, 1}, {0, 0, 0}, kIdentity) == std::nullopt);
  EXPECT_NE(placement_problem({4, 4, 4}, {1e308, 1, 1}, {0, 0, 0}, kIdentity), std::nullopt);  // beyond a float
  EXPECT_NE(placement_problem({4, 4, 4}, {1e-320, 1, 1}, {0, 0, 0}, kIdentity), std::nullopt);  // subnormal
  EXPECT_NE(placement_problem({4, 4, 4}, {1, 1, 1}, {1e39, 0, 0}, kIdentity), std::nullopt);
  EXPECT_NE(placement_problem({4, 4, 4}, {1, 1, 1}, {0, 0, 0}, {1, 0, 0, 1, 0, 0, 0, 0, 1}), std::nullopt);  // singular
  EXPECT_NE(placement_problem({4, 4, 4}, {1, 1, 1}, {0, 0, 0}, {NAN, 0, 0, 0, 1, 0, 0, 0, 1}), std::nullopt);
  const std::string bytes = ball_bytes();
  EXPECT_THROW(view(bytes, {1, 1, 1}, {0, 0, 0}, {0, 0, 0, 0, 1, 0, 0, 0, 1}).validate(), Error);
}

// ---- files from other tools --------------------------------------------------------------

bool have(const std::string& command) { return std::system(("command -v " + command + " >/dev/null 2>&1").c_str()) == 0; }

// Debian installs teem's tools as teem-unu, teem-gprobe; elsewhere they are unu, gprobe.
std::string teem(const std::string& tool) {
  if (have("teem-" + tool)) return "teem-" + tool;
  return have(tool) ? tool : "";
}

// The value teem's gage probes (tent kernel: trilinear) at a world position of `nrrd`.
double teem_value_at(const TempDir& dir, const std::string& nrrd, const float* p) {
  char cmd[1024];
  std::snprintf(cmd, sizeof cmd, "%s -i '%s' -k scalar -q val -pp %.9g %.9g %.9g > '%s' 2>&1", teem("gprobe").c_str(),
                nrrd.c_str(), double(p[0]), double(p[1]), double(p[2]), dir.file("probe.txt").c_str());
  if (std::system(cmd) != 0) return NAN;
  const std::string out = read_file(dir.file("probe.txt"));
  const std::size_t at = out.find(") = ");
  return at == std::string::npos ? NAN : std::atof(out.c_str() + at + 4);
}

Mesh cli_mesh(const TempDir& dir, const std::string& input, const std::string& extra, const std::string& name) {
  const auto r = run_cli("extract '" + input + "' --plain --iso 100.5 -q -o '" + dir.file(name) + "' " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return read_mesh(dir.file(name));
}

// The NRRD of the issue, written by teem: "space directions" flip x and y. The mesh is
// the axis-aligned one with x and y run backwards from the origin, and teem's own probe
// finds the isovalue at its vertices.
TEST(Orientation, FlippedNrrdFromTeem) {
  if (teem("unu").empty() || teem("gprobe").empty()) GTEST_SKIP() << "teem's unu and gprobe are not installed (teem-apps)";
  TempDir dir;
  write_file(dir.file("ball.raw"), ball_bytes());
  const std::string cmd = teem("unu") + " make -i '" + dir.file("ball.raw") + "' -t uint8 -s 20 16 12 -e raw -spc LPS "
                          "-orig '(10,20,30)' -dirs '(-0.7,0,0) (0,-0.9,0) (0,0,1)' -o '" + dir.file("ball.nrrd") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Mesh frame = cli_mesh(dir, dir.file("ball.raw"), "--dims 20 16 12 --type uint8 --spacing 0.7 0.9 1", "a.ply");
  const Mesh nrrd = cli_mesh(dir, dir.file("ball.nrrd"), "", "b.ply");
  ASSERT_EQ(frame.positions.size(), nrrd.positions.size());
  for (std::size_t v = 0; v < frame.vertex_count(); ++v) {
    ASSERT_NEAR(nrrd.positions[3 * v], 10 - frame.positions[3 * v], 1e-4);
    ASSERT_NEAR(nrrd.positions[3 * v + 1], 20 - frame.positions[3 * v + 1], 1e-4);
    ASSERT_NEAR(nrrd.positions[3 * v + 2], 30 + frame.positions[3 * v + 2], 1e-4);
  }
  EXPECT_EQ(inward_triangles(nrrd, world({6.3, 9.1, 5.2}, {0.7, 0.9, 1}, {10, 20, 30}, {-1, 0, 0, 0, -1, 0, 0, 0, 1})), 0u);
  // Plain Marching Cubes vertices lie on the interpolant's isosurface: where teem samples.
  for (std::size_t v = 0; v < nrrd.vertex_count(); v += nrrd.vertex_count() / 12)
    EXPECT_NEAR(teem_value_at(dir, dir.file("ball.nrrd"), &nrrd.positions[3 * v]), 100.5, 0.05) << "vertex " << v;
  // A permutation that is a mirror, also from unu.
  const std::string cmd2 = teem("unu") + " make -i '" + dir.file("ball.raw") + "' -t uint8 -s 20 16 12 -e raw -spc RAS "
                           "-orig '(1,2,3)' -dirs '(0,0.5,0) (2,0,0) (0,0,1)' -o '" + dir.file("perm.nrrd") + "'";
  ASSERT_EQ(std::system(cmd2.c_str()), 0);
  const Mesh perm = cli_mesh(dir, dir.file("perm.nrrd"), "", "c.ply");
  const Mat3 d{0, 1, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(inward_triangles(perm, world({6.3, 9.1, 5.2}, {0.5, 2, 1}, {1, 2, 3}, d)), 0u);
  EXPECT_EQ(measure_quality(perm).boundary_edges, 0u);
  for (std::size_t v = 0; v < perm.vertex_count(); v += perm.vertex_count() / 12)
    EXPECT_NEAR(teem_value_at(dir, dir.file("perm.nrrd"), &perm.positions[3 * v]), 100.5, 0.05) << "vertex " << v;
}

// ITK's reading of a MetaImage TransformMatrix (axis a's direction is numbers 3a..3a+2).
TEST(Orientation, MetaImageTransformMatrix) {
  TempDir dir;
  const std::string bytes = ball_bytes();
  write_file(dir.file("ball.raw"), bytes);
  write_file(dir.file("ball.mha"),
             "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
             "TransformMatrix = -1 0 0 0 -1 0 0 0 1\nOffset = 10 20 30\nElementSpacing = 0.7 0.9 1\n"
             "AnatomicalOrientation = RAI\nDimSize = 20 16 12\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" +
                 bytes);
  const Mesh frame = cli_mesh(dir, dir.file("ball.raw"), "--dims 20 16 12 --type uint8 --spacing 0.7 0.9 1", "a.ply");
  const Mesh mha = cli_mesh(dir, dir.file("ball.mha"), "", "b.ply");
  ASSERT_EQ(frame.positions.size(), mha.positions.size());
  for (std::size_t v = 0; v < frame.vertex_count(); ++v) {
    ASSERT_NEAR(mha.positions[3 * v], 10 - frame.positions[3 * v], 1e-4);
    ASSERT_NEAR(mha.positions[3 * v + 1], 20 - frame.positions[3 * v + 1], 1e-4);
  }
  // Out of core too: the raw source reports the same direction.
  const Mesh bricked = cli_mesh(dir, dir.file("ball.mha"), "--memory-limit 64M --brick 8", "c.ply");
  EXPECT_EQ(bricked.triangle_count(), mha.triangle_count());
  EXPECT_EQ(inward_triangles(bricked, world({6.3, 9.1, 5.2}, {0.7, 0.9, 1}, {10, 20, 30}, {-1, 0, 0, 0, -1, 0, 0, 0, 1})), 0u);
}

// `brick` keeps the direction (as the .vdb transform and in its metadata): the bricked
// file gives the mesh of the oriented file it came from.
TEST(Orientation, BrickKeepsTheDirection) {
  TempDir dir;
  const std::string bytes = ball_bytes();
  write_file(dir.file("ball.mha"),
             "ObjectType = Image\nNDims = 3\nTransformMatrix = 0 1 0 1 0 0 0 0 -1\nOffset = 1 2 3\n"
             "ElementSpacing = 0.5 0.25 2\nDimSize = 20 16 12\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" +
                 bytes);
  ASSERT_EQ(run_cli("brick '" + dir.file("ball.mha") + "' -q -o '" + dir.file("ball.vdb") + "'").exit_code, 0);
  const auto source = open_volume_source(dir.file("ball.vdb"));
  EXPECT_EQ(source->info().direction, (Mat3{0, 1, 0, 1, 0, 0, 0, 0, -1}));
  EXPECT_EQ(source->info().spacing, (Vec3{0.5, 0.25, 2}));
  const Mesh a = cli_mesh(dir, dir.file("ball.mha"), "", "a.ply");
  const Mesh b = cli_mesh(dir, dir.file("ball.vdb"), "", "b.ply");
  EXPECT_EQ(a.triangle_count(), b.triangle_count());
  const Vec3 centre = world({6.3, 9.1, 5.2}, {0.5, 0.25, 2}, {1, 2, 3}, {0, 1, 0, 1, 0, 0, 0, 0, -1});
  EXPECT_EQ(inward_triangles(a, centre), 0u);
  EXPECT_EQ(inward_triangles(b, centre), 0u);
}

// A MetaImage written by VTK (vtkMetaImageWriter: Offset, ElementSpacing printed to 17
// digits, "AnatomicalOrientation = ???", CenterOfRotation): our mesh lies where VTK's
// own Marching Cubes puts it.
TEST(Orientation, MetaImageFromVtkMatchesVtksMarchingCubes) {
  if (std::system("/usr/bin/python3 -c 'import vtk' >/dev/null 2>&1") != 0) GTEST_SKIP() << "VTK's Python module is missing";
  TempDir dir;
  write_file(dir.file("ball.raw"), ball_bytes());
  write_file(dir.file("write_with_vtk.py"), R"(import sys, vtk
d = sys.argv[1]
r = vtk.vtkImageReader2(); r.SetFileName(d + "/ball.raw"); r.SetDataScalarTypeToUnsignedChar()
r.SetDataExtent(0, 19, 0, 15, 0, 11); r.SetFileDimensionality(3); r.SetDataOrigin(-4, 5.5, 100); r.SetDataSpacing(0.7, 0.9, 1.3)
r.Update()
w = vtk.vtkMetaImageWriter(); w.SetFileName(d + "/vtk.mha"); w.SetInputData(r.GetOutput()); w.SetCompression(False); w.Write()
back = vtk.vtkMetaImageReader(); back.SetFileName(d + "/vtk.mha"); back.Update()
mc = vtk.vtkMarchingCubes(); mc.SetInputData(back.GetOutput()); mc.SetValue(0, 100.5); mc.Update()
print(" ".join("%.6f" % x for x in mc.GetOutput().GetBounds()))
)");
  const std::string out = dir.file("bounds.txt");
  ASSERT_EQ(std::system(("/usr/bin/python3 '" + dir.file("write_with_vtk.py") + "' '" + dir.path() + "' > '" + out + "' 2> '" +
                         dir.file("err.txt") + "'").c_str()),
            0)
      << read_file(dir.file("err.txt"));
  double b[6];
  ASSERT_EQ(std::sscanf(read_file(out).c_str(), "%lf %lf %lf %lf %lf %lf", &b[0], &b[1], &b[2], &b[3], &b[4], &b[5]), 6);
  ASSERT_NE(read_file(dir.file("vtk.mha")).find("AnatomicalOrientation = ???"), std::string::npos);
  const Mesh m = cli_mesh(dir, dir.file("vtk.mha"), "", "m.ply");
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::size_t v = 0; v < m.vertex_count(); ++v)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], m.positions[3 * v + a]);
      hi[a] = std::max(hi[a], m.positions[3 * v + a]);
    }
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(lo[a], b[2 * a], 2e-3) << a;  // our cut points keep 2^-10 of an edge from its ends
    EXPECT_NEAR(hi[a], b[2 * a + 1], 2e-3) << a;
  }
}

}  // namespace
}  // namespace eg::test
