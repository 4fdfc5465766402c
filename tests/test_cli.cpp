// The `edgegroups` executable end to end: outputs, the stats JSON contract, help, and
// every bad input giving one line on stderr, exit code 2 and no output file.
#include <gtest/gtest.h>
#include <zlib.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/test_support.h"

namespace eg {
namespace {

using test::run_cli;
using test::TempDir;

const std::string kDemo = std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz";

int line_count(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

std::string sphere_raw(const TempDir& tmp, const std::string& name, int n = 24) {
  const auto f = test::sphere_field({n, n, n}, {n / 2.0 - 0.3, n / 2.0 + 0.2, n / 2.0 - 0.1}, n / 3.0);
  const std::string path = tmp.file(name);
  test::write_file(path, std::string(reinterpret_cast<const char*>(f.data()), f.size() * sizeof(float)));
  return path;
}

TEST(Cli, ExtractsTheDemoVolumeWithTheStatsContract) {
  TempDir tmp;
  const auto r = run_cli("extract '" + kDemo + "' -o '" + tmp.file("demo.ply") + "' --iso 140.5 --stats '" +
                         tmp.file("s.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(test::file_exists(tmp.file("demo.ply")));
  const auto j = nlohmann::json::parse(test::read_file(tmp.file("s.json")));
  for (const char* k : {"triangles", "vertices", "quality", "topology", "timing"}) EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"min", "p01", "mean", "below_0_1", "degenerate", "histogram"}) EXPECT_TRUE(j["quality"].contains(k)) << k;
  for (const char* k : {"boundary_edges", "nonmanifold_edges", "duplicate_vertices"}) EXPECT_TRUE(j["topology"].contains(k)) << k;
  for (const char* k : {"seconds", "mvoxels_per_second"}) EXPECT_TRUE(j["timing"].contains(k)) << k;
  EXPECT_EQ(j["quality"]["histogram"].size(), 20u);
  EXPECT_GT(j["triangles"].get<long>(), 10000);
  EXPECT_EQ(j["topology"]["duplicate_vertices"].get<long>(), 0);
  EXPECT_EQ(j["topology"]["nonmanifold_edges"].get<long>(), 0);
  // The same report from `quality --json` on the written mesh.
  const auto q = run_cli("quality '" + tmp.file("demo.ply") + "' --json");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  const auto jq = nlohmann::json::parse(q.out);
  EXPECT_EQ(jq["triangles"], j["triangles"]);
  EXPECT_EQ(jq["vertices"], j["vertices"]);
  EXPECT_EQ(jq["quality"]["histogram"], j["quality"]["histogram"]);
  EXPECT_EQ(jq["topology"], j["topology"]);
}

// The CLI without flags is the library's default options: the same bytes.
TEST(Cli, DefaultModeIsTheLibrarysDefaultOptions) {
  TempDir tmp;
  const auto r = run_cli("extract '" + kDemo + "' -o '" + tmp.file("a.ply") + "' --iso 140.5 -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Volume volume = read_volume(kDemo);
  write_mesh(tmp.file("b.ply"), extract(volume.view(), ExtractOptions{140.5}));
  const std::string a = test::read_file(tmp.file("a.ply")), b = test::read_file(tmp.file("b.ply"));
  EXPECT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == b) << "the CLI's default mode and ExtractOptions{iso} give different meshes";
  // And --plain is ExtractOptions::plain.
  const auto p = run_cli("extract '" + kDemo + "' -o '" + tmp.file("c.ply") + "' --iso 140.5 -q --plain");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  write_mesh(tmp.file("d.ply"), extract(volume.view(), ExtractOptions::plain(140.5)));
  EXPECT_TRUE(test::read_file(tmp.file("c.ply")) == test::read_file(tmp.file("d.ply")));
  EXPECT_FALSE(test::read_file(tmp.file("c.ply")) == a);
}

TEST(Cli, WritesEveryFormatAndNormals) {
  TempDir tmp;
  const std::string in = sphere_raw(tmp, "ball.raw");
  for (const char* out : {"m.ply", "m.obj", "m.stl", "m.drc", "m.glb"}) {
    const std::string normals = std::string(out) == "m.stl" ? "" : " --normals";  // STL cannot carry them
    const auto r = run_cli("extract '" + in + "' --dims 24 24 24 --type float32 --iso 0 -q -o '" + tmp.file(out) + "'" + normals);
    ASSERT_EQ(r.exit_code, 0) << out << ": " << r.err;
    const Mesh m = read_mesh(tmp.file(out));
    EXPECT_GT(m.triangle_count(), 500u) << out;
    EXPECT_EQ(measure_quality(m).boundary_edges, 0u) << out;
    if (!normals.empty()) EXPECT_EQ(m.normals.size(), m.positions.size()) << out;
  }
  const auto stl = run_cli("extract '" + in + "' --dims 24 24 24 --type float32 --iso 0 --normals -q -o '" + tmp.file("n.stl") + "'");
  EXPECT_EQ(stl.exit_code, 2);
  EXPECT_NE(stl.err.find("STL cannot carry normals"), std::string::npos) << stl.err;
}

TEST(Cli, SpacingAndOriginGiveWorldCoordinates) {
  TempDir tmp;
  const std::string in = sphere_raw(tmp, "ball.raw");
  // Plain MC: its cut points scale with the spacing (Macet's projection does not).
  ASSERT_EQ(run_cli("extract '" + in + "' --plain --dims 24 24 24 --type float32 --iso 0 -q -o '" + tmp.file("a.ply") + "'").exit_code, 0);
  ASSERT_EQ(run_cli("extract '" + in + "' --plain --dims 24 24 24 --type float32 --iso 0 -q --spacing 2 1 0.5 --origin 10 20 30 -o '" +
                    tmp.file("b.ply") + "'")
                .exit_code,
            0);
  const Mesh a = read_mesh(tmp.file("a.ply")), b = read_mesh(tmp.file("b.ply"));
  ASSERT_EQ(a.positions.size(), b.positions.size());
  const double s[3] = {2, 1, 0.5}, o[3] = {10, 20, 30};
  for (std::size_t i = 0; i < a.positions.size(); ++i) ASSERT_NEAR(b.positions[i], o[i % 3] + s[i % 3] * a.positions[i], 1e-4);
}

TEST(Cli, IsovalueOutsideTheRangeWarnsAndWritesAnEmptyMesh) {
  TempDir tmp;
  const auto r = run_cli("extract '" + kDemo + "' -o '" + tmp.file("e.ply") + "' --iso 1000");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("outside the data range"), std::string::npos) << r.err;
  EXPECT_EQ(read_mesh(tmp.file("e.ply")).triangle_count(), 0u);
}

TEST(Cli, PlainMakesPlainTheDefaultButExplicitOptionsWin) {
  TempDir tmp;
  auto stats = [&](const std::string& flags) {
    const auto r = run_cli("extract '" + kDemo + "' -q --iso 140.5 -o '" + tmp.file("m.ply") + "' --stats '" + tmp.file("s.json") + "' " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(test::read_file(tmp.file("s.json")));
  };
  const auto quality = stats(""), plain = stats("--plain"), mixed = stats("--plain --table edgegroup");
  EXPECT_EQ(quality["table"], "dynamic");
  EXPECT_EQ(quality["cut_policy"]["macet"], "warp");
  EXPECT_EQ(quality["cut_policy"]["displace"], 0.3);
  EXPECT_EQ(plain["table"], "classic");
  EXPECT_EQ(plain["cut_policy"]["macet"], "none");
  EXPECT_EQ(plain["cut_policy"]["displace"], 0.0);
  EXPECT_EQ(mixed["table"], "edgegroup");
  EXPECT_EQ(mixed["cut_policy"]["macet"], "none");
  EXPECT_GT(quality["quality"]["min"].get<double>(), 10 * plain["quality"]["min"].get<double>());
  EXPECT_EQ(quality["triangles"], plain["triangles"]);  // same topology, better triangles
}

TEST(Cli, FaceGroupsBecomeAPlyFaceProperty) {
  TempDir tmp;
  const auto r = run_cli("extract '" + kDemo + "' -q --plain --iso 140.5 --face-groups -o '" + tmp.file("g.ply") + "' --stats '" +
                         tmp.file("s.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string ply = test::read_file(tmp.file("g.ply"));
  const auto header_end = ply.find("end_header\n") + 11;
  ASSERT_NE(ply.find("property uchar edge_group\n"), std::string::npos);
  const auto j = nlohmann::json::parse(test::read_file(tmp.file("s.json")));
  const std::size_t v = j["vertices"], t = j["triangles"];
  EXPECT_EQ(ply.size() - header_end, 12 * v + 14 * t);  // x y z floats; count, 3 indices, group
  // Group of each face, read back, matches the stats histogram; group 2 dominates the worst.
  std::array<std::size_t, 8> histogram{};
  for (std::size_t f = 0; f < t; ++f) ++histogram[std::uint8_t(ply[header_end + 12 * v + 14 * f + 13])];
  for (int g = 0; g < 8; ++g) EXPECT_EQ(histogram[g], j["edge_groups"]["histogram"][g].get<std::size_t>());
  EXPECT_GT(j["edge_groups"]["worst_1000"][2].get<int>(), 500);
  EXPECT_EQ(read_mesh(tmp.file("g.ply")).triangle_count(), t);  // other readers skip the property
}

TEST(Cli, HelpAndVersion) {
  for (const char* cmd : {"--help", "extract --help", "quality --help", "groups --help"}) {
    const auto r = run_cli(cmd);
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_FALSE(r.out.empty()) << cmd;
  }
  const auto h = run_cli("extract --help");
  for (const char* flag : {"--iso", "--dims", "--type", "--spacing", "--origin", "--threads", "--normals", "--stats", "--quiet",
                           "--table", "--displace", "--macet", "--plain", "--face-groups"})
    EXPECT_NE(h.out.find(flag), std::string::npos) << flag;
  EXPECT_NE(run_cli("--version").out.find(version()), std::string::npos);
}

// A bad input: exit 2, exactly one line on stderr mentioning `needle`, and no file in
// the output directory.
void expect_clean_failure(const std::string& args, const std::string& needle, const TempDir& out_dir) {
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
  EXPECT_TRUE(test::list_dir(out_dir.path()).empty()) << args;
}

TEST(Cli, BadInputsFailCleanly) {
  TempDir in, out;
  const std::string o = " -o '" + out.file("x.ply") + "' --iso 0.5";
  const std::string ball = sphere_raw(in, "ball.raw");
  // Truncated: fewer bytes than dims x type.
  test::write_file(in.file("short_10x10x10_uint8.raw"), std::string(999, '\1'));
  expect_clean_failure("extract '" + in.file("short_10x10x10_uint8.raw") + "'" + o, "short_10x10x10_uint8.raw", out);
  // Size not matching dims x type size.
  expect_clean_failure("extract '" + ball + "' --dims 20 20 20 --type float32" + o, "ball.raw", out);
  // Unknown type.
  expect_clean_failure("extract '" + ball + "' --dims 24 24 24 --type complex128" + o, "complex128", out);
  // Zero and absurd dimensions.
  expect_clean_failure("extract '" + ball + "' --dims 0 24 24 --type float32" + o, "dims", out);
  expect_clean_failure("extract '" + ball + "' --dims 4000000000 4000000000 4000000000 --type float32" + o, "ball.raw", out);
  // No dims at all for a raw file.
  expect_clean_failure("extract '" + ball + "'" + o, "--dims", out);
  // Corrupt gzip.
  test::write_file(in.file("bad_4x4x4_uint8.raw.gz"), std::string("\x1f\x8b\x08\x00garbage-not-deflate", 24));
  expect_clean_failure("extract '" + in.file("bad_4x4x4_uint8.raw.gz") + "'" + o, "bad_4x4x4_uint8.raw.gz", out);
  // Missing input.
  expect_clean_failure("extract '" + in.file("nope.raw") + "' --dims 2 2 2 --type uint8" + o, "nope.raw", out);
  // NRRD with an unsupported encoding; MHD with a missing field.
  test::write_file(in.file("v.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\n12345678");
  expect_clean_failure("extract '" + in.file("v.nrrd") + "'" + o, "bzip2", out);
  test::write_file(in.file("v.mhd"), "ObjectType = Image\nNDims = 3\nElementType = MET_UCHAR\nElementDataFile = v.raw\n");
  expect_clean_failure("extract '" + in.file("v.mhd") + "'" + o, "DimSize", out);
  // Unknown output format; missing output directory (the input is fine).
  expect_clean_failure("extract '" + kDemo + "' -o '" + out.file("x.vtk") + "' --iso 140.5", ".vtk", out);
  expect_clean_failure("extract '" + kDemo + "' -o '" + out.file("no/such/dir/x.ply") + "' --iso 140.5", "no/such/dir", out);
  // An output "directory" that is a file.
  test::write_file(in.file("plain"), "x");
  expect_clean_failure("extract '" + kDemo + "' -o '" + in.file("plain") + "/x.ply' --iso 140.5", "plain", out);
  // Usage errors.
  expect_clean_failure("extract '" + kDemo + "' -o '" + out.file("x.ply") + "'", "--iso", out);
  expect_clean_failure("extract '" + kDemo + "' -o '" + out.file("x.ply") + "' --iso 140.5 --threads -3", "threads", out);
  expect_clean_failure("frobnicate", "frobnicate", out);
  // quality on a malformed mesh.
  test::write_file(in.file("bad.ply"), "ply\nformat binary_little_endian 1.0\nelement vertex 10\nend_header\n123");
  expect_clean_failure("quality '" + in.file("bad.ply") + "'", "bad.ply", out);
}

}  // namespace
}  // namespace eg
