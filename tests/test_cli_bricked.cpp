// `edgegroups extract` out of core (.vdb inputs, --memory-limit, --brick): the same mesh
// as in core, streamed to any format, and every bad input refused with one line, exit
// code 2 and no output file.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/test_support.h"

namespace eg {
namespace {

using test::run_cli;
using test::TempDir;

const std::string kDemo = std::string(EG_SOURCE_DIR) + "/data/silicium_98x34x34_uint8.raw.gz";

// The demo volume unpacked to a raw file (the out-of-core path reads raw files in place).
std::string demo_raw(const TempDir& tmp) {
  const Volume v = read_volume(kDemo);
  const std::string path = tmp.file("silicium_98x34x34_uint8.raw");
  test::write_file(path, std::string(reinterpret_cast<const char*>(v.bytes.data()), v.bytes.size()));
  return path;
}

void expect_same_counts(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.vertex_count(), b.vertex_count());
  EXPECT_EQ(a.triangle_count(), b.triangle_count());
  const QualityReport qa = measure_quality(a), qb = measure_quality(b);
  EXPECT_EQ(qa.euler_characteristic, qb.euler_characteristic);
  EXPECT_EQ(qa.boundary_edges, qb.boundary_edges);
  EXPECT_EQ(qb.duplicate_vertices, 0u);
  EXPECT_DOUBLE_EQ(qa.min, qb.min);  // the same triangles, so the same worst one
}

TEST(CliBricked, RawWithAMemoryLimitGivesTheInCoreMesh) {
  TempDir tmp;
  const std::string raw = demo_raw(tmp);
  for (const char* mode : {"--plain", "", "--cell kuhn", "--cell bcc --normals"}) {
    SCOPED_TRACE(mode);
    const std::string common = "extract '" + raw + "' --iso 140.5 -q " + mode;
    ASSERT_EQ(run_cli(common + " -o '" + tmp.file("in.ply") + "'").exit_code, 0);
    const auto r = run_cli(common + " --memory-limit 64M --brick 16 -o '" + tmp.file("ooc.ply") + "' --stats '" +
                           tmp.file("s.json") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_same_counts(read_mesh(tmp.file("in.ply")), read_mesh(tmp.file("ooc.ply")));
    const auto j = nlohmann::json::parse(test::read_file(tmp.file("s.json")));
    EXPECT_EQ(j["bricks"]["count"].get<long>(), 7 * 3 * 3);  // ceil(97/16) x ceil(33/16)^2
    EXPECT_LE(j["bricks"]["active"].get<long>(), j["bricks"]["count"].get<long>());
    EXPECT_EQ(j["triangles"].get<std::size_t>(), read_mesh(tmp.file("ooc.ply")).triangle_count());
  }
}

TEST(CliBricked, StreamsEveryFormat) {
  TempDir tmp;
  const std::string raw = demo_raw(tmp);
  ASSERT_EQ(run_cli("extract '" + raw + "' --iso 140.5 -q -o '" + tmp.file("in.ply") + "'").exit_code, 0);
  const Mesh in = read_mesh(tmp.file("in.ply"));
  for (const char* out : {"m.ply", "m.obj", "m.stl", "m.drc"}) {
    const auto r = run_cli("extract '" + raw + "' --iso 140.5 -q --brick 32 -o '" + tmp.file(out) + "'");
    ASSERT_EQ(r.exit_code, 0) << out << ": " << r.err;
    const Mesh m = read_mesh(tmp.file(out));
    EXPECT_EQ(m.triangle_count(), in.triangle_count()) << out;
    EXPECT_EQ(measure_quality(m).boundary_edges, measure_quality(in).boundary_edges) << out;
    EXPECT_TRUE(m.face_groups.empty()) << out;  // only with --face-groups
  }
  ASSERT_EQ(run_cli("extract '" + raw + "' --iso 140.5 -q --brick 32 --face-groups -o '" + tmp.file("g.ply") + "'").exit_code, 0);
  EXPECT_NE(test::read_file(tmp.file("g.ply")).find("property uchar edge_group"), std::string::npos);
  EXPECT_EQ(test::read_file(tmp.file("m.ply")).find("edge_group"), std::string::npos);
}

TEST(CliBricked, BrickedVdbGivesTheInCoreMesh) {
  TempDir tmp;
  const std::string vdb = tmp.file("si.vdb");
  const auto b = run_cli("brick '" + kDemo + "' -o '" + vdb + "' --brick 32 -q");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  ASSERT_EQ(run_cli("extract '" + kDemo + "' --iso 140.5 -q -o '" + tmp.file("in.ply") + "'").exit_code, 0);
  const auto r = run_cli("extract '" + vdb + "' --iso 140.5 -q --memory-limit 64M -o '" + tmp.file("ooc.ply") +
                         "' --stats '" + tmp.file("s.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_counts(read_mesh(tmp.file("in.ply")), read_mesh(tmp.file("ooc.ply")));
  const auto j = nlohmann::json::parse(test::read_file(tmp.file("s.json")));
  EXPECT_EQ(j["bricks"]["brick"].get<int>(), 32);  // the size the file's ranges were stored for
  EXPECT_EQ(j["input"]["dims"], nlohmann::json({98, 34, 34}));
  EXPECT_EQ(j["input"]["type"], "uint8");
  // Truncated: one line, exit 2, no output.
  const std::string bytes = test::read_file(vdb);
  test::write_file(tmp.file("cut.vdb"), bytes.substr(0, bytes.size() / 2));
  const auto c = run_cli("extract '" + tmp.file("cut.vdb") + "' --iso 140.5 -o '" + tmp.file("cut.ply") + "'");
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
  EXPECT_FALSE(test::file_exists(tmp.file("cut.ply")));
}

void expect_refused(const std::string& args, const std::string& output, const std::string& needle) {
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(test::file_exists(output)) << output;
}

TEST(CliBricked, BadInputsAreRefusedAndLeaveNothing) {
  TempDir tmp;
  const std::string raw = demo_raw(tmp), out = tmp.file("m.ply");
  expect_refused("extract '" + raw + "' --iso 140.5 --memory-limit 4K -o '" + out + "'", out, "memory limit");
  expect_refused("extract '" + raw + "' --iso 140.5 --memory-limit lots -o '" + out + "'", out, "memory-limit");
  expect_refused("extract '" + kDemo + "' --iso 140.5 --memory-limit 64M -o '" + out + "'", out, "edgegroups brick");
  expect_refused("extract '" + raw + "' --iso 140.5 --brick 16 -o '" + tmp.file("no/such/dir/m.ply") + "'",
                 tmp.file("no/such/dir/m.ply"), "m.ply");
  test::write_file(tmp.file("short_98x34x34_uint8.raw"), std::string(1000, '\0'));
  expect_refused("extract '" + tmp.file("short_98x34x34_uint8.raw") + "' --iso 1 --brick 16 -o '" + out + "'", out,
                 "short_98x34x34_uint8.raw");
  EXPECT_TRUE(test::list_dir(tmp.path()).size() == 2u);  // the two inputs, no temporaries
}

}  // namespace
}  // namespace eg
