// `edgegroups extract --pieces`: a neuroglancer precomputed multi-resolution mesh
// directory (io/precomputed_mesh.h) that neuroglancer's decoder takes (the checks of
// support/pieces_check.h), whose fragments hold the single-file mesh's triangles brick
// by brick, vertices within the quantization step, placed by the info's transform on an
// anisotropic, offset grid; the same bytes for any thread count; and the requests it
// cannot carry refused before any work.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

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

// Extracts into a pieces directory and into one PLY with `flags`, and compares them:
// every vertex within one quantization step, or within `moved` cells (the quality
// mode's vertices put back onto their brick faces). Returns the largest vertex distance
// (world units).
double check_against_single_file(const std::string& flags, int bits, double moved = 0.0) {
  TempDir out;
  const std::string common = "extract '" + volume().path + "' -q --iso 0" + kGrid + " " + flags;
  const auto a = test::run_cli(common + " --pieces --draco-bits " + std::to_string(bits) + " -o '" + out.file("ng") + "/'");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  const auto b = test::run_cli(common + " -o '" + out.file("whole.ply") + "'");
  EXPECT_EQ(b.exit_code, 0) << b.err;
  const Mesh whole = read_mesh(out.file("whole.ply"));
  EXPECT_GT(whole.triangle_count(), 1000u);
  const std::vector<test::DecodedFragment> fragments = test::read_pieces(out.file("ng"));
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

TEST(Pieces, SameBytesForAnyThreadCount) {
  TempDir out;
  const std::string common = "extract '" + volume().path + "' -q --iso 0" + kGrid + " --no-repair --pieces";
  for (const char* threads : {"1", "2"}) {
    const auto r = test::run_cli(common + " --threads " + threads + " -o '" + out.file(std::string("t") + threads) + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const char* f : {"info", "1.index", "1", "segment_properties/info"})
    EXPECT_TRUE(test::read_file(out.file(std::string("t1/") + f)) == test::read_file(out.file(std::string("t2/") + f))) << f;
}

TEST(Pieces, RefusesWhatFragmentsCannotCarry) {
  TempDir out;
  const std::string common = "extract '" + volume().path + "' -q --iso 0 --brick 8 --pieces -o '" + out.file("ng") + "'";
  struct Case {
    const char* flags;
    const char* needle;
  };
  for (const Case& c : {Case{"", "repair pass"}, Case{"--plain --normals", "positions only"},
                        Case{"--plain --face-groups", "positions only"}, Case{"--plain --draco-bits 12", "10 or 16"}}) {
    const auto r = test::run_cli(common + " " + c.flags);
    EXPECT_EQ(r.exit_code, 2) << c.flags;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_FALSE(test::file_exists(out.file("ng/1.index"))) << c.flags;
  }
}

}  // namespace
}  // namespace eg
