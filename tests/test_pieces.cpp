// `edgegroups extract --pieces`: a neuroglancer precomputed multi-resolution mesh
// directory (io/precomputed_mesh.h) that neuroglancer's decoder takes (the checks of
// support/pieces_check.h), whose fragments hold the single-file mesh's triangles brick
// by brick, vertices within the quantization step, placed by the info's transform on an
// anisotropic, offset grid (in the default mode the repaired mesh's); the same bytes for
// any thread count; and the requests it cannot carry refused before any work.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "support/pieces_check.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::TempDir;

struct Volume {
  TempDir tmp;
  std::string path;
  Volume() {
    path = tmp.file("torus_40x34x30_float32.raw");
    const std::vector<float> f = test::torus_field({40, 34, 30}, {19.5, 16.5, 14.2}, 11.0, 5.5);
    test::write_file(path, std::string(reinterpret_cast<const char*>(f.data()), f.size() * sizeof(float)));
  }
};

const Volume& volume() {
  static const Volume v;
  return v;
}

const char* kGrid = " --spacing 1 1.5 2 --origin 3 -2 1 --brick 8";

// Where the repair pass moves vertices in every brick (test::noisy_field).
struct NoisyVolume {
  TempDir tmp;
  std::string path;
  NoisyVolume() {
    path = tmp.file("noisy_40x34x30_float32.raw");
    const std::vector<float> f = test::noisy_field({40, 34, 30});
    test::write_file(path, std::string(reinterpret_cast<const char*>(f.data()), f.size() * sizeof(float)));
  }
};

const NoisyVolume& noisy() {
  static const NoisyVolume v;
  return v;
}

// Extracts into a pieces directory and into one PLY with `flags`, and compares them:
// every vertex within one quantization step, or within `moved` cells (the quality
// mode's vertices put back onto their brick faces). Returns the largest vertex distance
// (world units).
// `slabs`: the mesh's bricks come in slabs (the default mode's repair pass).
double check_against_single_file(const std::string& flags, int bits, double moved = 0.0, bool slabs = false) {
  TempDir out;
  const std::string common = "extract '" + volume().path + "' -q --iso 0" + kGrid + " " + flags;
  const auto a = test::run_cli(common + " --pieces --draco-bits " + std::to_string(bits) + " -o '" + out.file("ng") + "/'");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  const auto b = test::run_cli(common + " -o '" + out.file("whole.ply") + "'");
  EXPECT_EQ(b.exit_code, 0) << b.err;
  const Mesh whole = read_mesh(out.file("whole.ply"));
  EXPECT_GT(whole.triangle_count(), 1000u);
  std::vector<test::DecodedFragment> fragments = test::read_pieces(out.file("ng"));
  if (slabs) fragments = test::in_slab_order(std::move(fragments));
  EXPECT_GT(fragments.size(), 20u);
  // One quantization step of a brick on every axis, in world units (spacing 2 at most).
  const double step = 8.0 / double((1 << bits) - 1) * 2.0;
  const double seam = step * std::sqrt(3.0);
  return test::compare_pieces(fragments, whole, std::max(seam, moved * 2.0 * std::sqrt(3.0)), seam);
}

TEST(Pieces, PlainModeCoversTheSingleFileMesh) {
  const double worst = check_against_single_file("--plain", 16);
  EXPECT_GT(worst, 0.0);  // quantized, so not exact
  check_against_single_file("--plain", 10);
}

// Macet's projection moves vertices up to --macet-max-move (0.5 cells): some cross their
// brick's faces and are put back (onto the face, or clamped), the same in every fragment.
TEST(Pieces, QualityModeWithoutRepairMeetsWithoutCracks) {
  const double worst = check_against_single_file("--no-repair", 16, 0.5);
  EXPECT_GT(worst, 8.0 / 65535 * 2.0 * std::sqrt(3.0));  // some vertices were put back (else the rule is untested)
}

// The vertices of `points` within `tolerance` of a vertex of `mesh` (a hash grid of
// cells of `tolerance`).
std::vector<bool> near_vertices(const std::vector<std::array<double, 3>>& points, const Mesh& mesh, double tolerance) {
  auto cell = [&](double x) { return std::int64_t(std::floor(x / tolerance)); };
  std::map<std::array<std::int64_t, 3>, std::vector<std::size_t>> grid;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    grid[{cell(mesh.positions[3 * v]), cell(mesh.positions[3 * v + 1]), cell(mesh.positions[3 * v + 2])}].push_back(v);
  std::vector<bool> out(points.size(), false);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::array<double, 3>& p = points[i];
    for (int dx = -1; dx <= 1 && !out[i]; ++dx)
      for (int dy = -1; dy <= 1 && !out[i]; ++dy)
        for (int dz = -1; dz <= 1 && !out[i]; ++dz) {
          const auto it = grid.find({cell(p[0]) + dx, cell(p[1]) + dy, cell(p[2]) + dz});
          if (it == grid.end()) continue;
          for (const std::size_t v : it->second) {
            double d = 0;
            for (int a = 0; a < 3; ++a) d += (p[std::size_t(a)] - mesh.positions[3 * v + std::size_t(a)]) * (p[std::size_t(a)] - mesh.positions[3 * v + std::size_t(a)]);
            if (std::sqrt(d) <= tolerance) out[i] = true;
          }
        }
  }
  return out;
}

// The default mode (the repair pass on), where the pass moves vertices: each brick's
// fragment holds the repaired mesh's triangles of that brick (the same count, in slab
// order of the bricks, within the quantization or the quality mode's put-back moves),
// and its vertices are the repaired positions: a fragment vertex lies within a
// quantization step of a repaired vertex wherever it lies within one of an unrepaired
// vertex (only the put-back ones lie near neither), and many lie near a repaired vertex
// only (the moved ones).
TEST(Pieces, DefaultModeHoldsTheRepairedMesh) {
  TempDir out;
  const std::string flags = " --repair-threshold 0.5";
  const std::string common = "extract '" + noisy().path + "' -q --iso 0" + kGrid;
  const auto a = test::run_cli(common + flags + " --pieces -o '" + out.file("ng") + "/' --stats '" + out.file("s.json") + "'");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(test::run_cli(common + flags + " -o '" + out.file("repaired.ply") + "'").exit_code, 0);
  ASSERT_EQ(test::run_cli(common + " --no-repair -o '" + out.file("unrepaired.ply") + "'").exit_code, 0);
  const auto stats = nlohmann::json::parse(test::read_file(out.file("s.json")));
  const std::size_t moved = stats["repair"]["vertices_changed"].get<std::size_t>();
  EXPECT_GT(moved, 100u);
  const Mesh repaired = read_mesh(out.file("repaired.ply")), unrepaired = read_mesh(out.file("unrepaired.ply"));
  EXPECT_EQ(stats["triangles"].get<std::size_t>(), repaired.triangle_count());
  ASSERT_EQ(repaired.triangle_count(), unrepaired.triangle_count());  // the pass keeps the triangles
  const std::vector<test::DecodedFragment> fragments = test::in_slab_order(test::read_pieces(out.file("ng")));
  EXPECT_GT(fragments.size(), 20u);
  const double step = 8.0 / 65535 * 2.0 * std::sqrt(3.0);  // one quantization step, spacing 2 at most
  test::compare_pieces(fragments, repaired, 0.5 * 2.0 * std::sqrt(3.0), step);
  std::size_t repaired_only = 0, unrepaired_only = 0, vertices = 0;
  for (const test::DecodedFragment& f : fragments) {
    const std::vector<bool> r = near_vertices(f.world, repaired, step), u = near_vertices(f.world, unrepaired, step);
    for (std::size_t i = 0; i < f.world.size(); ++i) {
      repaired_only += r[i] && !u[i];
      unrepaired_only += u[i] && !r[i];
    }
    vertices += f.world.size();
  }
  EXPECT_EQ(unrepaired_only, 0u) << "of " << vertices << " fragment vertices";
  EXPECT_GT(repaired_only, moved / 2) << "of " << vertices << " fragment vertices";
}

TEST(Pieces, SameBytesForAnyThreadCount) {
  for (const char* mode : {"--no-repair", "--repair-threshold 0.5"}) {
    SCOPED_TRACE(mode);
    TempDir out;
    const std::string common = "extract '" + noisy().path + "' -q --iso 0" + kGrid + " --pieces " + mode;
    for (const char* threads : {"1", "2"}) {
      const auto r = test::run_cli(common + " --threads " + threads + " -o '" + out.file(std::string("t") + threads) + "'");
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    for (const char* f : {"info", "1.index", "1", "segment_properties/info"})
      EXPECT_TRUE(test::read_file(out.file(std::string("t1/") + f)) == test::read_file(out.file(std::string("t2/") + f))) << f;
  }
}

TEST(Pieces, RefusesWhatFragmentsCannotCarry) {
  TempDir out;
  const std::string common = "extract '" + volume().path + "' -q --iso 0 --brick 8 --pieces -o '" + out.file("ng") + "'";
  struct Case {
    const char* flags;
    const char* needle;
  };
  for (const Case& c : {Case{"--box 0 0 0 20 20 20", "repair pass on a box"}, Case{"--plain --normals", "positions only"},
                        Case{"--plain --face-groups", "positions only"}, Case{"--plain --draco-bits 12", "10 or 16"}}) {
    const auto r = test::run_cli(common + " " + c.flags);
    EXPECT_EQ(r.exit_code, 2) << c.flags;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_FALSE(test::file_exists(out.file("ng/1.index"))) << c.flags;
  }
}

}  // namespace
}  // namespace eg
