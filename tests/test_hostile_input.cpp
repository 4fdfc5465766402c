// The hostile-input cases, end to end through the CLI: each bad input or option exits 2
// with one line naming the problem (never 1, never a crash), unfinished writes leave
// nothing behind whatever ends the process, outputs never replace what they must not,
// and data files stay inside their header's directory.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>

#include "engine/extract_options.h"
#include "io/atomic_file.h"
#include "support/error_of.h"
#include "support/test_support.h"

extern char** environ;

namespace eg::test {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::StartsWith;

// Exit 2 and exactly one line on stderr, holding `part`.
void expect_input_error(const CliResult& r, const std::string& part) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, StartsWith("edgegroups: "));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr(part));
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// A 16^3 uint8 ball (bright inside), as NAME_16x16x16_uint8.raw.
std::string ball(const TempDir& dir, const std::string& name = "ball_16x16x16_uint8.raw") {
  std::string bytes(16 * 16 * 16, '\0');
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const double r = std::sqrt((x - 7.2) * (x - 7.2) + (y - 7.6) * (y - 7.6) + (z - 8.1) * (z - 8.1));
        bytes[std::size_t((z * 16 + y) * 16 + x)] = char(std::uint8_t(std::max(0.0, 250 - 40 * r)));
      }
  write_file(dir.file(name), bytes);
  return dir.file(name);
}

// ---- options ---------------------------------------------------------------------------

TEST(HostileInput, IsovaluesMustBeFiniteNumbers) {
  TempDir dir;
  const std::string in = ball(dir);
  for (const char* iso : {"nan", "inf", "-inf", "''", "1e400", "12abc", "' '"}) {
    expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --iso " + iso),
                       "--iso must be a finite number");
    expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --memory-limit 64M --iso " + iso),
                       "--iso must be a finite number");
  }
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply"))), "--iso is required");
  EXPECT_THAT(list_dir(dir.path()), ::testing::ElementsAre("ball_16x16x16_uint8.raw"));
}

TEST(HostileInput, SpacingsWhosePositionsAreNotFloatsAreRefused) {
  TempDir dir;
  const std::string in = ball(dir);
  for (const char* mode : {"", "--memory-limit 64M", "--brick 8"})
    expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --spacing 1e308 1 1 " + mode),
                       "beyond what a float holds");
  expect_input_error(run_cli("brick " + quoted(in) + " -o " + quoted(dir.file("b.vdb")) + " --spacing 1e-320 1 1"),
                     "spacing must be finite and at least 1.2e-38");
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --origin 1e39 0 0"),
                     "beyond what a float holds");
  EXPECT_THAT(list_dir(dir.path()), ::testing::ElementsAre("ball_16x16x16_uint8.raw"));
}

TEST(HostileInput, ThreadsBeyondTheHardwareAreClampedWithOneWarning) {
  TempDir dir;
  const std::string in = ball(dir);
  const std::string used = std::to_string(resolved_threads(0));  // every hardware thread, at most 256
  const char* why = resolved_threads(0) == kMaxThreads ? "the most an extraction takes" : "the hardware threads";
  ASSERT_EQ(run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("one.ply")) + " --iso 100.5 --threads 1").err, "");
  for (const char* threads : {"1000000", "2147483647"})
    for (const char* mode : {"", " --memory-limit 64M"}) {
      const auto r = run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --threads " +
                             threads + mode);
      EXPECT_EQ(r.exit_code, 0) << r.err;
      // One line, ours: oneTBB's own warning about workers it will not start is not reached.
      EXPECT_EQ(r.err, std::string("edgegroups: warning: threads: ") + threads + " asked for, " + used + " used (" + why + ")\n");
      EXPECT_EQ(read_file(dir.file("m.ply")), read_file(dir.file("one.ply"))) << threads << mode;
    }
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --threads 99999999999"),
                     "--threads");
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --threads -1"),
                     "--threads");
}

TEST(HostileInput, SpacingTimesDimsBeyondAFloatIsRefusedBeforeWork) {
  TempDir dir;
  const std::string in = ball(dir);  // 16 samples: 15 cells per axis
  // Each number is a float, the farthest sample (15 * 1.2e37 = 1.8e38) is not.
  for (const char* mode : {"", " --memory-limit 64M", " --plain --cell bcc"})
    expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) +
                               " --iso 100.5 --spacing 1 1.2e37 1" + mode),
                       in + ": spacing 1 1.2e+37 1 and origin 0 0 0 put samples beyond what a float holds "
                            "(|coordinate| > 1.7e38)");
  // Half of that fits: every coordinate and normal written is finite.
  ASSERT_EQ(run_cli("extract " + quoted(in) + " -q --normals -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --spacing 1 5e36 1").exit_code, 0);
  const Mesh m = read_mesh(dir.file("m.ply"));
  ASSERT_GT(m.triangle_count(), 0u);
  for (float p : m.positions) ASSERT_TRUE(std::isfinite(p));
  for (float n : m.normals) ASSERT_TRUE(std::isfinite(n));
  EXPECT_THAT(list_dir(dir.path()), ::testing::UnorderedElementsAre("ball_16x16x16_uint8.raw", "m.ply"));
}

// ---- non-finite samples ----------------------------------------------------------------

// Every mode of extraction: in core and out of core, with and without the repair pass,
// both Macet variants, the other tables, both lattices.
const char* const kRepairModes[] = {"", "--macet transform", "--table edgegroup", "--memory-limit 64M", "--brick 8"};
const char* const kModesWithoutRepair[] = {"--no-repair",        "--plain",
                                           "--macet transform --no-repair", "--table classic --no-repair",
                                           "--cell bcc",         "--cell kuhn",
                                           "--memory-limit 64M --no-repair", "--memory-limit 64M --plain"};

std::string float_volume(const TempDir& dir, const std::string& stem, const Dims& d, const std::vector<float>& v) {
  const std::string name = stem + "_" + std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]) +
                           "_float32.raw";
  write_file(dir.file(name), std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));
  return dir.file(name);
}

// A sphere of radius 6 (positive inside) with a fixed 8% of its samples replaced by the
// given values in turn.
std::vector<float> sprinkled_sphere(const std::vector<float>& values) {
  std::vector<float> v(20 * 20 * 20);
  std::mt19937 rng(11);
  std::size_t next = 0;
  for (int z = 0; z < 20; ++z)
    for (int y = 0; y < 20; ++y)
      for (int x = 0; x < 20; ++x) {
        float& f = v[std::size_t((z * 20 + y) * 20 + x)];
        f = float(6.0 - std::sqrt((x - 9.3) * (x - 9.3) + (y - 9.7) * (y - 9.7) + (z - 8.1) * (z - 8.1)));
        if (rng() % 100 < 8) f = values[next++ % values.size()];
      }
  return v;
}

// Extracts `in` at `iso` with `mode` and normals into OUT.ply; the mesh, every
// coordinate and normal of which must be finite (and each normal of unit length).
Mesh finite_mesh(const TempDir& dir, const std::string& in, const std::string& iso, const std::string& mode) {
  const std::string out = dir.file("m.ply");
  const auto r = run_cli("extract " + quoted(in) + " -q --normals -o " + quoted(out) + " --iso " + iso + " " + mode);
  EXPECT_EQ(r.exit_code, 0) << mode << ": " << r.err;
  if (r.exit_code != 0) return {};
  Mesh m = read_mesh(out);
  for (float p : m.positions) EXPECT_TRUE(std::isfinite(p)) << mode;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const float* n = m.normals.data() + 3 * v;
    EXPECT_NEAR(std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]), 1.0, 1e-5) << mode;
  }
  return m;
}

TEST(HostileInput, InfiniteSamplesAreBeyondEveryIsovalue) {
  TempDir dir;
  // 2 x 2 cells stacked along y and z, their x = 0 face at `lo`, their x = 1 face at
  // `hi`: a plane where the plain cut puts it, whatever the mode: at the finite end of an
  // edge to an infinity, in the middle between -inf and +inf.
  const float inf = INFINITY, margin = 1.0f / 1024;
  struct Case {
    float lo, hi, x;
  };
  for (const Case& c : {Case{-1, inf, margin}, Case{-inf, 1, 1 - margin}, Case{-inf, inf, 0.5f}}) {
    std::vector<float> v;
    for (int i = 0; i < 9; ++i) v.insert(v.end(), {c.lo, c.hi});
    const std::string in = float_volume(dir, "cells", {2, 3, 3}, v);
    std::vector<const char*> modes(std::begin(kModesWithoutRepair), std::end(kModesWithoutRepair));
    modes.insert(modes.end(), std::begin(kRepairModes), std::end(kRepairModes));
    for (const char* mode : modes) {
      const Mesh m = finite_mesh(dir, in, "0", mode);
      // A bcc cell centre is the mean of its corners: NaN between -inf and +inf.
      if (std::string(mode) == "--cell bcc" && c.lo == -inf && c.hi == inf)
        EXPECT_EQ(m.triangle_count(), 0u);
      else
        EXPECT_GT(m.triangle_count(), 0u) << mode;
      for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        const float* p = m.positions.data() + 3 * v;
        // Bcc's centre vertices lie on the lattice's diagonal edges, the displacement
        // moves cut points toward edge middles: exactly at x only for plain cuts.
        if (std::string(mode) == "--plain" || std::string(mode) == "--memory-limit 64M --plain")
          EXPECT_EQ(p[0], c.x) << mode;
        EXPECT_TRUE(p[0] >= 0 && p[0] <= 1) << mode << ": x = " << p[0];
        EXPECT_LT(m.normals[3 * v], 0.0f) << mode << ": normals point toward decreasing values (-x)";
      }
    }
  }
  // Infinities sprinkled over a sphere: in core, out of core and from a bricked .vdb the
  // same mesh.
  for (const std::vector<float>& values : {std::vector<float>{inf, -inf}, std::vector<float>{inf}, std::vector<float>{-inf}}) {
    const std::string in = float_volume(dir, "sprinkled", {20, 20, 20}, sprinkled_sphere(values));
    ASSERT_EQ(run_cli("brick " + quoted(in) + " -q -o " + quoted(dir.file("s.vdb"))).exit_code, 0);
    for (const char* mode : {"", "--no-repair", "--macet transform", "--plain"}) {
      const Mesh in_core = finite_mesh(dir, in, "0.5", mode);
      ASSERT_GT(in_core.triangle_count(), 100u) << mode;
      EXPECT_TRUE(identical(in_core, finite_mesh(dir, in, "0.5", std::string(mode) + " --memory-limit 64M"))) << mode;
      EXPECT_TRUE(identical(in_core, finite_mesh(dir, dir.file("s.vdb"), "0.5", mode))) << mode;
    }
    for (const char* mode : kModesWithoutRepair) EXPECT_GT(finite_mesh(dir, in, "0.5", mode).triangle_count(), 100u) << mode;
  }
}

// Two cells along x crossed by the plane y = 0.5; a NaN corner of the second.
std::string nan_cells(const TempDir& dir) {
  std::vector<float> v(3 * 2 * 2);
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) v[std::size_t((z * 2 + y) * 3 + x)] = float(y);
  v[2] = NAN;  // (2, 0, 0)
  return float_volume(dir, "nan_cells", {3, 2, 2}, v);
}

void expect_no_triangles_in_nan_cells(const TempDir& dir, const std::string& mode) {
  const Mesh m = finite_mesh(dir, nan_cells(dir), "0.5", mode);
  const bool lattice = mode.find("--cell") != std::string::npos;
  // Cubes: nothing in the second cell. Tetrahedra: none with the NaN point makes
  // triangles, so no vertex on an edge from it (the nearest would be at (2, 0.5, 0)).
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const float* p = m.positions.data() + 3 * v;
    if (!lattice) EXPECT_LE(p[0], 1.0f) << mode << ": a vertex in the NaN cell";
    else EXPECT_GT(std::hypot(p[0] - 2.0, p[1], p[2]), 0.55) << mode << ": a vertex on an edge from the NaN point";
  }
  // Bcc needs two cell centres, and the second is NaN (the mean of its corners).
  if (mode != "--cell bcc") EXPECT_GT(m.triangle_count(), 0u) << mode;
  // NaN among many finite samples.
  const std::string in = float_volume(dir, "nan_sphere", {20, 20, 20}, sprinkled_sphere({NAN, INFINITY, -INFINITY}));
  EXPECT_GT(finite_mesh(dir, in, "0.5", mode).triangle_count(), 100u) << mode;
}

TEST(HostileInput, NanCellsGiveNoTrianglesInEveryMode) {
  TempDir dir;
  for (const char* mode : kModesWithoutRepair) expect_no_triangles_in_nan_cells(dir, mode);
  for (const char* mode : kRepairModes) expect_no_triangles_in_nan_cells(dir, mode);
}

// ---- .vdb ------------------------------------------------------------------------------

TEST(HostileInput, TheIssuesCorruptVdbExitsTwo) {
  TempDir dir;
  // The issue's recipe: a 12^3 volume bricked with zip, 71 zero bytes inserted at 9360.
  std::string bytes(12 * 12 * 12, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = char((i * 37) % 251);
  write_file(dir.file("s_12x12x12_uint8.raw"), bytes);
  ASSERT_EQ(run_cli("brick " + quoted(dir.file("s_12x12x12_uint8.raw")) + " -o " + quoted(dir.file("s.vdb")) + " --compression zip -q").exit_code, 0);
  const std::string vdb = read_file(dir.file("s.vdb"));
  write_file(dir.file("bad.vdb"), vdb.substr(0, 9360) + std::string(71, '\0') + vdb.substr(9360));
  expect_input_error(run_cli("extract " + quoted(dir.file("bad.vdb")) + " -o " + quoted(dir.file("m.ply")) + " --iso 60.5"),
                     "corrupt OpenVDB file");
  // A metadata string claiming 4 GB: refused before OpenVDB allocates it.
  std::string huge = vdb;
  const std::size_t at = huge.find("edgegroups_voxel_type");
  ASSERT_NE(at, std::string::npos);
  const std::uint32_t n = 0xfffffff0;
  std::memcpy(&huge[at + 21 + 4 + 6], &n, 4);
  write_file(dir.file("huge.vdb"), huge);
  expect_input_error(run_cli("extract " + quoted(dir.file("huge.vdb")) + " -o " + quoted(dir.file("m.ply")) + " --iso 60.5"),
                     "runs past its data");
  EXPECT_FALSE(file_exists(dir.file("m.ply")));
}

// ---- meshes ----------------------------------------------------------------------------

TEST(HostileInput, AnEmptyMeshIsAValidFileInEveryFormat) {
  TempDir dir;
  const std::string in = ball(dir);
  for (const char* ext : {"ply", "obj", "stl", "drc"})
    for (const char* mode : {"", "--memory-limit 64M"}) {
      const std::string out = dir.file(std::string("e.") + ext);
      const auto r = run_cli("extract " + quoted(in) + " -q -o " + quoted(out) + " --iso 1000 " + mode);
      EXPECT_EQ(r.exit_code, 0) << ext << " " << mode << ": " << r.err;
      const Mesh m = read_mesh(out);
      EXPECT_EQ(m.vertex_count(), 0u) << ext;
      EXPECT_EQ(m.triangle_count(), 0u) << ext;
    }
}

// The child's peak resident memory in MB, running the CLI with `args`.
long peak_megabytes(const std::vector<std::string>& args, int* exit_code) {
  std::vector<char*> argv{const_cast<char*>(EG_CLI)};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid;
  if (posix_spawn(&pid, EG_CLI, nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  struct rusage usage {};
  ::wait4(pid, &status, 0, &usage);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return usage.ru_maxrss / 1024;
}

TEST(HostileInput, DracoBitsDoNotBuyMemory) {
  TempDir dir;
  const std::string in = ball(dir);
  int code = -1;
  const long mb = peak_megabytes({"extract", in, "-q", "-o", dir.file("m.drc"), "--iso", "100.5", "--draco-bits", "30"}, &code);
  EXPECT_EQ(code, 0);
#ifndef EG_TEST_SANITIZE
  EXPECT_LT(mb, 400) << "peak memory of a tiny mesh at 30 bits";  // it was 2 GB
#endif
  // Positions survive to float precision.
  ASSERT_EQ(run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("m.ply")) + " --iso 100.5").exit_code, 0);
  const Mesh a = read_mesh(dir.file("m.ply")), b = read_mesh(dir.file("m.drc"));
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f}, blo[3] = {1e9f, 1e9f, 1e9f}, bhi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::size_t v = 0; v < a.vertex_count(); ++v)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], a.positions[3 * v + k]), hi[k] = std::max(hi[k], a.positions[3 * v + k]);
      blo[k] = std::min(blo[k], b.positions[3 * v + k]), bhi[k] = std::max(bhi[k], b.positions[3 * v + k]);
    }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(lo[k], blo[k], 1e-5);
    EXPECT_NEAR(hi[k], bhi[k], 1e-5);
  }
}

TEST(HostileInput, StrictMeshReaders) {
  TempDir dir;
  const std::string in = ball(dir);
  ASSERT_EQ(run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("m.ply")) + " --iso 100.5").exit_code, 0);
  // A binary PLY whose counts disagree with its data.
  write_file(dir.file("long.ply"), read_file(dir.file("m.ply")) + std::string(26, '\0'));
  expect_input_error(run_cli("quality " + quoted(dir.file("long.ply"))), "26 bytes after the last element");
  // Faces of fewer than three vertices.
  write_file(dir.file("f.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                "0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
  expect_input_error(run_cli("quality " + quoted(dir.file("f.ply"))), "a face with 2 vertices (at least 3)");
  // Garbage named .obj, and raw bytes quoted escaped.
  write_file(dir.file("g.obj"), std::string("\x7f" "ELF\x02\x01\x01\n\x00\x00garbage", 16));
  expect_input_error(run_cli("quality " + quoted(dir.file("g.obj"))), "unknown statement '\\x7fELF\\x02\\x01\\x01'");
  write_file(dir.file("h.ply"), "ply\nformat ascii 1.0\n\x01\x02 x\nend_header\n");
  expect_input_error(run_cli("quality " + quoted(dir.file("h.ply"))), "unexpected '\\x01\\x02'");
  // A binary STL with bytes past its facets.
  ASSERT_EQ(run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("m.stl")) + " --iso 100.5").exit_code, 0);
  write_file(dir.file("long.stl"), read_file(dir.file("m.stl")) + "xyz");
  expect_input_error(run_cli("quality " + quoted(dir.file("long.stl"))), "facets");
}

// ---- outputs ---------------------------------------------------------------------------

TEST(HostileInput, StatsMustNotBeTheMeshOrTheInput) {
  TempDir dir;
  const std::string in = ball(dir);
  ASSERT_EQ(run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("m.ply")) + " --iso 100.5").exit_code, 0);
  const std::string mesh = read_file(dir.file("m.ply"));
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("m.ply")) + " --iso 100.5 --stats " +
                             quoted(dir.path() + "/./m.ply")),
                     "-o and --stats name the same file");
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("x.ply")) + " --iso 100.5 --stats " + quoted(in)),
                     "the input and --stats name the same file");
  // A hard link is the same file under another name.
  ASSERT_EQ(::link(in.c_str(), dir.file("h.vdb").c_str()), 0);
  expect_input_error(run_cli("brick " + quoted(in) + " -o " + quoted(dir.file("h.vdb"))), "the input and -o name the same file");
  EXPECT_EQ(read_file(dir.file("m.ply")), mesh);
  EXPECT_FALSE(file_exists(dir.file("x.ply")));
}

TEST(HostileInput, DevicesAndFifosAreNotReplacedSymlinksAre) {
  TempDir dir;
  const std::string in = ball(dir);
  // A device node (any name: the CLI's extension check comes first for /dev/null).
  EXPECT_THAT(error_of([] { io::AtomicFile f("/dev/null"); }, ErrorCode::IoError), HasSubstr("not a regular file"));
  ASSERT_EQ(::mkfifo(dir.file("fifo.ply").c_str(), 0600), 0);
  expect_input_error(run_cli("extract " + quoted(in) + " -o " + quoted(dir.file("fifo.ply")) + " --iso 100.5"),
                     "not a regular file");
  struct stat st {};
  ASSERT_EQ(::lstat(dir.file("fifo.ply").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  // A symlink to a device: the link is replaced by the mesh, the device stays.
  ASSERT_EQ(::symlink("/dev/null", dir.file("link.ply").c_str()), 0);
  EXPECT_EQ(run_cli("extract " + quoted(in) + " -q -o " + quoted(dir.file("link.ply")) + " --iso 100.5").exit_code, 0);
  ASSERT_EQ(::lstat(dir.file("link.ply").c_str(), &st), 0);
  EXPECT_TRUE(S_ISREG(st.st_mode));
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

// Starts the CLI with `args`; the environment gets EDGEGROUPS_NO_TMPFILE when `named`.
pid_t start_cli(const std::vector<std::string>& args, bool named) {
  std::vector<char*> argv{const_cast<char*>(EG_CLI)};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
  if (named) env_strings.emplace_back("EDGEGROUPS_NO_TMPFILE=1");
  std::vector<char*> envp;
  for (std::string& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  // The signals' default actions, whatever this process inherited (nohup ignores SIGHUP).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  posix_spawn(&pid, EG_CLI, &actions, &attr, argv.data(), envp.data());
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

std::vector<std::string> hidden_files(const std::string& dir) {
  std::vector<std::string> hidden;
  for (const std::string& f : list_dir(dir))
    if (f[0] == '.') hidden.push_back(f);
  return hidden;
}

// A noise volume whose mesh takes seconds to encode as .drc: the temporary exists all
// that time (the Draco sink holds the mesh until it ends).
std::string slow_input(const TempDir& dir) {
  std::string bytes(64 * 64 * 64, '\0');
  std::mt19937 rng(7);
  for (char& c : bytes) c = char(rng() & 0xff);
  write_file(dir.file("noise_64x64x64_uint8.raw"), bytes);
  return dir.file("noise_64x64x64_uint8.raw");
}

TEST(HostileInput, SignalsRemoveTheTemporaryAndExitWith128PlusTheSignal) {
  TempDir in_dir;
  const std::string in = slow_input(in_dir);
  for (const auto& [sig, code] : std::vector<std::pair<int, int>>{{SIGINT, 130}, {SIGTERM, 143}, {SIGHUP, 129}}) {
    TempDir out;
    const pid_t pid = start_cli({"extract", in, "-q", "--plain", "--memory-limit", "64M", "--iso", "127.5", "-o", out.file("m.drc")},
                                /*named=*/true);
    ASSERT_GT(pid, 0);
    // Wait until the named temporary is there, then stop the process.
    bool seen = false;
    for (int i = 0; i < 2000 && !seen; ++i) {
      seen = !hidden_files(out.path()).empty();
      if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_TRUE(seen) << "no temporary appeared";
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << "signal " << sig;
    EXPECT_EQ(WEXITSTATUS(status), code) << "signal " << sig;
    EXPECT_THAT(list_dir(out.path()), IsEmpty()) << "signal " << sig;
  }
}

TEST(HostileInput, KillMinusNineLeavesNothingWhereThereIsOTmpfile) {
  TempDir in_dir, out;
  const std::string in = slow_input(in_dir);
  const pid_t pid = start_cli({"extract", in, "-q", "--plain", "--memory-limit", "64M", "--iso", "127.5", "-o", out.file("m.drc")},
                              /*named=*/false);
  ASSERT_GT(pid, 0);
  // Wait until the process holds the anonymous temporary (its /proc fd link names the
  // directory: "DIR/#INODE (deleted)" for O_TMPFILE), so the kill lands while the mesh is being written.
  bool open_seen = false;
  for (int i = 0; i < 2000 && !open_seen; ++i) {
    const std::string fds = "/proc/" + std::to_string(pid) + "/fd";
    for (const std::string& fd : list_dir(fds)) {
      char target[4096];
      const ssize_t n = ::readlink((fds + "/" + fd).c_str(), target, sizeof target - 1);
      if (n > 0 && std::string(target, size_t(n)).rfind(out.path() + "/", 0) == 0) open_seen = true;
    }
    if (!open_seen) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(open_seen) << "the temporary was never open";
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_THAT(hidden_files(out.path()), IsEmpty());
  const std::vector<std::string> left = list_dir(out.path());
  if (WIFSIGNALED(status) && !left.empty()) {
    // Killed after the mesh was linked (e.g. in the exit's leak check under ASan on a fast
    // machine): then it is the whole mesh, byte for byte what an uninterrupted run writes.
    ASSERT_EQ(left, std::vector<std::string>{"m.drc"});
    TempDir ref;
    ASSERT_EQ(run_cli("extract " + quoted(in) + " -q --plain --memory-limit 64M --iso 127.5 -o " + quoted(ref.file("m.drc"))).exit_code, 0);
    EXPECT_EQ(read_file(out.file("m.drc")), read_file(ref.file("m.drc")));
  }
}

// ---- volume headers ----------------------------------------------------------------------

std::string gzip(const std::string& data) {
  uLongf n = compressBound(uLong(data.size())) + 32;
  std::string out(n, '\0');
  z_stream zs{};
  deflateInit2(&zs, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = uInt(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = uInt(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

TEST(HostileInput, AGzipNrrdInflatingPastItsSizesIsRefused) {
  TempDir dir;
  const std::string header = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n";
  write_file(dir.file("ok.nrrd"), header + gzip(std::string(64, '\x07')));
  write_file(dir.file("long.nrrd"), header + gzip(std::string(65, '\x07')));
  EXPECT_EQ(run_cli("extract " + quoted(dir.file("ok.nrrd")) + " -q -o " + quoted(dir.file("m.ply")) + " --iso 3").exit_code, 0);
  expect_input_error(run_cli("extract " + quoted(dir.file("long.nrrd")) + " -q -o " + quoted(dir.file("m.ply")) + " --iso 3"),
                     "decompressed data is larger than expected");
}

TEST(HostileInput, DataFilesStayInTheHeadersDirectory) {
  TempDir dir;
  ASSERT_EQ(::mkdir(dir.file("sub").c_str(), 0700), 0);
  write_file(dir.file("sub/data.raw"), std::string(64, '\x07'));
  write_file(dir.file("outside.raw"), std::string(64, '\x09'));
  const std::string nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\ndata file: ";
  write_file(dir.file("sub/ok.nhdr"), nrrd + "./data.raw\n");
  write_file(dir.file("sub/up.nhdr"), nrrd + "../outside.raw\n");
  write_file(dir.file("sub/passwd.nhdr"), nrrd + "../../../../etc/passwd\n");
  write_file(dir.file("sub/abs.mhd"), "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = " +
                                          dir.file("outside.raw") + "\n");
  const std::string out = " -q -o " + quoted(dir.file("m.ply")) + " --iso 8";
  EXPECT_EQ(run_cli("extract " + quoted(dir.file("sub/ok.nhdr")) + out).exit_code, 0);
  expect_input_error(run_cli("extract " + quoted(dir.file("sub/up.nhdr")) + out),
                     "'data file' '../outside.raw' is outside the header's directory (pass --allow-external-data");
  expect_input_error(run_cli("extract " + quoted(dir.file("sub/passwd.nhdr")) + out), "is outside the header's directory");
  expect_input_error(run_cli("extract " + quoted(dir.file("sub/abs.mhd")) + out), "ElementDataFile '");
  expect_input_error(run_cli("extract " + quoted(dir.file("sub/abs.mhd")) + out), "is an absolute path");
  EXPECT_EQ(run_cli("extract " + quoted(dir.file("sub/up.nhdr")) + out + " --allow-external-data").exit_code, 0);
  EXPECT_EQ(run_cli("extract " + quoted(dir.file("sub/abs.mhd")) + out + " --allow-external-data").exit_code, 0);
  // Out of core, and in the converter, the same rule.
  expect_input_error(run_cli("extract " + quoted(dir.file("sub/up.nhdr")) + out + " --memory-limit 64M"), "outside");
  expect_input_error(run_cli("brick " + quoted(dir.file("sub/up.nhdr")) + " -o " + quoted(dir.file("b.vdb"))), "outside");
}

}  // namespace
}  // namespace eg::test
