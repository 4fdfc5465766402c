// edgegroups-mpi (mpi/, tools/mpi/): under mpirun with 1, 2 and 3 ranks the file is
// byte-identical to `edgegroups extract --memory-limit ...` with the same flags, on open
// and closed surfaces, in plain, quality (--no-repair) and default (repair pass) modes,
// for every format, also where the repair pass moves vertices at the rank seams; a
// failure on any rank gives every rank a non-zero exit, one message and no file. And the
// partition itself: contiguous, balanced, with symmetric neighbours. With --pieces, the
// neuroglancer directory is byte-identical to `edgegroups extract --pieces` for 1, 2 and
// 3 ranks, its fragments cover the single-file mesh, and each rank streams its fragments
// (holding a brick's, not its part), also when the copy into the data file fails.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "accel/brick_order.h"
#include "engine/brick_ranges.h"
#include "engine/repair.h"
#include "mpi/partition.h"
#include "mpi/rank_repair.h"
#include "mpi/rank_spool.h"
#include "mpi/repair_state.h"
#include "support/pieces_check.h"
#include "support/test_support.h"

namespace eg {
namespace {

using test::TempDir;

test::CliResult run_mpi(int ranks, const std::string& args, const std::string& mpirun_flags = "") {
  return test::run_command(std::string("'") + EG_MPIEXEC + "' --allow-run-as-root --oversubscribe " + mpirun_flags +
                           "-np " + std::to_string(ranks) + " '" + EG_MPI_CLI + "' " + args);
}

std::string write_raw(const TempDir& tmp, const std::string& name, const std::vector<float>& field) {
  const std::string path = tmp.file(name);
  test::write_file(path, std::string(reinterpret_cast<const char*>(field.data()), field.size() * sizeof(float)));
  return path;
}

// A closed surface (a torus inside the box) and an open one (a wavy field cut by every
// face), with partial bricks at the far faces.
struct Volumes {
  TempDir tmp;
  std::string closed, open;
  Volumes() {
    const Dims dc{50, 43, 37}, dopen{45, 38, 29};
    closed = write_raw(tmp, "torus_50x43x37_float32.raw", test::torus_field(dc, {24.5, 21.0, 18.2}, 14.0, 6.5));
    open = write_raw(tmp, "wavy_45x38x29_float32.raw", test::wavy_field(dopen));
  }
};

const Volumes& volumes() {
  static const Volumes v;
  return v;
}

// A noisy open surface through every brick slab: the default mode's repair pass has work
// everywhere, so also at every rank seam.
std::string noisy_volume(const TempDir& tmp, const Dims& dims = {40, 36, 60}) {
  return write_raw(tmp,
                   "noisy_" + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                       "_float32.raw",
                   test::noisy_field(dims));
}

// A MetaImage header over noisy_volume(tmp)'s samples with a mirrored and rotated
// direction and a spacing (triangles wound the other way); returns its path.
std::string mirrored_header(const TempDir& tmp) {
  const std::string header = tmp.file("mirror.mhd");
  test::write_file(header, "ObjectType = Image\nNDims = 3\nDimSize = 40 36 60\nElementType = MET_FLOAT\n"
                           "ElementSpacing = 1 1 1.5\nTransformMatrix = -1 0 0 0 0.8 0.6 0 -0.6 0.8\n"
                           "Offset = 3 4 5\nElementDataFile = noisy_40x36x60_float32.raw\n");
  return header;
}

// `edgegroups extract` out of core with `flags`, then edgegroups-mpi with the same flags
// on `ranks` ranks: the same bytes.
void expect_same_file(const std::string& input, const std::string& flags, int ranks, const std::string& ext = "ply") {
  TempDir tmp;
  const std::string ref = tmp.file("ref." + ext), out = tmp.file("mpi." + ext);
  const std::string common = "extract '" + input + "' -q --memory-limit 64M " + flags;
  const auto r = test::run_cli(common + " -o '" + ref + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto m = run_mpi(ranks, common + " -o '" + out + "'");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const std::string a = test::read_file(ref), b = test::read_file(out);
  ASSERT_GT(a.size(), 400u);
  EXPECT_TRUE(a == b) << "files differ: " << a.size() << " vs " << b.size() << " bytes (" << flags << ", " << ranks
                      << " ranks)";
  EXPECT_EQ(test::list_dir(tmp.path()).size(), 2u);  // no temporary left behind
}

// The default mode (the repair pass across the ranks), any format: the same bytes as
// the single process, and the same repair statistics in --stats. Returns the single
// process's vertices changed by the pass.
std::size_t expect_same_repaired_file(const std::string& input, const std::string& flags, int ranks,
                                      const std::string& ext) {
  TempDir tmp;
  const std::string ref = tmp.file("ref." + ext), out = tmp.file("mpi." + ext);
  const std::string common = "extract '" + input + "' -q --memory-limit 64M " + flags;
  const auto r = test::run_cli(common + " -o '" + ref + "' --stats '" + tmp.file("ref.json") + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto m = run_mpi(ranks, common + " -o '" + out + "' --stats '" + tmp.file("mpi.json") + "'");
  EXPECT_EQ(m.exit_code, 0) << m.err;
  if (r.exit_code != 0 || m.exit_code != 0) return 0;
  const std::string a = test::read_file(ref), b = test::read_file(out);
  EXPECT_GT(a.size(), 400u);
  EXPECT_TRUE(a == b) << "files differ: " << a.size() << " vs " << b.size() << " bytes (" << flags << ", " << ranks
                      << " ranks)";
  const auto single = nlohmann::json::parse(test::read_file(tmp.file("ref.json")))["repair"];
  const auto job = nlohmann::json::parse(test::read_file(tmp.file("mpi.json")));
  for (const char* key : {"vertices_changed", "passes", "foldovers"})
    EXPECT_EQ(single[key].get<double>(), job["repair"][key].get<double>()) << key;
  // The pass's steps extract again only where it has work (the bounds on what a rank
  // holds: DefaultModeStepsHoldLittleOfTheMesh, PlyPartIsStreamedThroughTheSpool).
  double halo = 0, steps = 0, chain = 0;
  for (const auto& rank : job["mpi"]["per_rank"]) {
    halo += rank["halo_bricks"].get<double>();
    steps += rank["repair_steps"].get<double>();
    chain += rank["repair_bytes_received"].get<double>();
  }
  if (ranks == 1) EXPECT_EQ(chain, 0.0);  // no chain, no other rank's bad cells
  if (single["passes"].get<double>() == 0) EXPECT_EQ(halo + steps, 0.0);  // no bad cell anywhere: nothing again
  if (single["vertices_changed"].get<double>() > 0) EXPECT_GT(steps * halo, 0.0);
  return single["vertices_changed"].get<std::size_t>();
}

TEST(Mpi, DefaultModeSameBytesOnClosedAndOpenSurfaces) {
  for (int ranks : {1, 2, 3})
    for (const char* ext : {"ply", "drc"}) {
      SCOPED_TRACE(std::to_string(ranks) + " " + ext);
      expect_same_repaired_file(volumes().closed, "--iso 0 --brick 8", ranks, ext);
      expect_same_repaired_file(volumes().open, "--iso 0.1 --brick 8", ranks, ext);
    }
}

// Where the pass moves vertices near the seams: a noisy surface, with the default
// threshold (a few vertices) and a higher one (thousands, at every seam), bricks smaller
// than, equal to and larger than a repair tile, with normals and face groups.
TEST(Mpi, DefaultModeRepairAcrossRankSeamsSameBytes) {
  TempDir tmp;
  const std::string noisy = noisy_volume(tmp);
  for (int ranks : {1, 2, 3}) {
    SCOPED_TRACE(ranks);
    EXPECT_GT(expect_same_repaired_file(noisy, "--iso 0.3 --brick 8", ranks, "ply"), 0u);  // 3 vertices
    EXPECT_GT(expect_same_repaired_file(noisy, "--iso 0 --brick 12 --repair-threshold 0.6", ranks, "drc"), 1000u);
    EXPECT_GT(expect_same_repaired_file(noisy, "--iso 0.2 --brick 32 --repair-threshold 0.5 --normals --face-groups "
                                               "--spacing 1 1 1.5",
                                        ranks, "ply"),
              1000u);
  }
}

// The pass's changes patched into the spool in the file's frame: a mirrored and rotated
// direction (positions and normals moved, triangles wound the other way) and a spacing,
// with normals and face groups (what the format carries: OBJ no groups, STL neither),
// where the pass moves about a thousand vertices, also at the rank seams (an STL spool
// patches the positions of the foreign vertices too).
TEST(Mpi, DefaultModeRepairUnderAMirroredDirectionSameBytes) {
  TempDir tmp;
  const std::string noisy = noisy_volume(tmp), header = mirrored_header(tmp);
  for (int ranks : {1, 2, 3})
    for (const std::string ext : {"ply", "drc", "obj", "stl"}) {
      SCOPED_TRACE(std::to_string(ranks) + " " + ext);
      const std::string carried = ext == "stl" ? "" : ext == "obj" ? " --normals" : " --normals --face-groups";
      EXPECT_GT(expect_same_repaired_file(header, "--iso 0.2 --brick 32 --repair-threshold 0.5" + carried, ranks, ext),
                1000u);
    }
}

// The default mode on a larger noisy volume with work in most tiles: a step holds a
// small part of a rank's mesh (its tiles' reach), the output path a piece.
TEST(Mpi, DefaultModeStepsHoldLittleOfTheMesh) {
  TempDir tmp;
  const std::string input = noisy_volume(tmp, {96, 96, 96});
  for (int ranks : {1, 2}) {
    SCOPED_TRACE(ranks);
    const std::string flags = "--iso 0.1 --brick 16 --repair-threshold 0.4";
    EXPECT_GT(expect_same_repaired_file(input, flags, ranks, "ply"), 100u);
    const auto m = run_mpi(ranks, "extract '" + input + "' -q --memory-limit 64M " + flags + " -o '" +
                                      tmp.file("s.ply") + "' --stats '" + tmp.file("s.json") + "'");
    ASSERT_EQ(m.exit_code, 0) << m.err;
    for (const auto& r : nlohmann::json::parse(test::read_file(tmp.file("s.json")))["mpi"]["per_rank"]) {
      const double part = 12 * r["vertices"].get<double>() + 12 * r["triangles"].get<double>();
      EXPECT_GT(r["repair_steps"].get<double>(), 10.0);
      EXPECT_GT(r["repair_step_held_bytes"].get<double>(), 0.0);
      EXPECT_LT(r["repair_step_held_bytes"].get<double>(), part / 4);
      EXPECT_LT(r["held_mesh_bytes"].get<double>(), part / 8);
    }
  }
}

TEST(Mpi, ClosedSurfaceSameBytesForOneTwoThreeRanks) {
  for (int ranks : {1, 2, 3})
    for (const char* mode : {"--plain", "--no-repair"}) {
      SCOPED_TRACE(std::string(mode) + " " + std::to_string(ranks));
      expect_same_file(volumes().closed, std::string("--iso 0 --brick 8 ") + mode, ranks);
    }
}

TEST(Mpi, OpenSurfaceSameBytesForOneTwoThreeRanks) {
  for (int ranks : {1, 2, 3})
    for (const char* mode : {"--plain", "--no-repair"}) {
      SCOPED_TRACE(std::string(mode) + " " + std::to_string(ranks));
      expect_same_file(volumes().open, std::string("--iso 0.1 --brick 8 ") + mode, ranks);
    }
}

TEST(Mpi, NormalsAndFaceGroupsSameBytes) {
  for (int ranks : {2, 3}) {
    expect_same_file(volumes().closed, "--iso 0 --brick 8 --no-repair --normals --face-groups", ranks);
    expect_same_file(volumes().open, "--iso 0.1 --brick 16 --plain --normals", ranks);
    expect_same_file(volumes().open, "--iso 0.1 --brick 16 --plain --normals", ranks, "obj");  // "vn", "f a//a"
  }
}

TEST(Mpi, EveryFormatSameBytes) {
  for (const char* ext : {"drc", "obj", "stl"}) {
    SCOPED_TRACE(ext);
    expect_same_file(volumes().closed, "--iso 0 --brick 8 --plain", 3, ext);
  }
}

TEST(Mpi, BrickedVdbWithStoredRangesSameBytes) {
  TempDir tmp;
  const std::string vdb = tmp.file("torus.vdb");
  const auto b = test::run_cli("brick '" + volumes().closed + "' -o '" + vdb + "' --brick 32 -q");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  for (int ranks : {2, 3}) expect_same_file(vdb, "--iso 0 --no-repair", ranks);
}

TEST(Mpi, WeldedAndWatertightWithSeamTraffic) {
  TempDir tmp;
  const std::string out = tmp.file("m.ply"), stats = tmp.file("s.json");
  const auto m = run_mpi(3, "extract '" + volumes().closed + "' -q --iso 0 --brick 8 --plain -o '" + out +
                                "' --stats '" + stats + "'");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const QualityReport q = measure_quality(read_mesh(out));
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.nonmanifold_edges, 0u);
  EXPECT_EQ(q.duplicate_vertices, 0u);
  EXPECT_EQ(q.euler_characteristic, 0);  // a torus
  const auto j = nlohmann::json::parse(test::read_file(stats));
  ASSERT_EQ(j["mpi"]["ranks"].get<int>(), 3);
  double triangles = 0, vertices = 0, sent = 0, received = 0;
  for (const auto& r : j["mpi"]["per_rank"]) {
    triangles += r["triangles"].get<double>();
    vertices += r["vertices"].get<double>();
    sent += r["seam_pairs_sent"].get<double>();
    received += r["seam_pairs_received"].get<double>();
    EXPECT_GT(r["bricks"].get<double>(), 0);
  }
  EXPECT_EQ(triangles, j["triangles"].get<double>());
  EXPECT_EQ(vertices, j["vertices"].get<double>());
  EXPECT_EQ(std::size_t(j["triangles"].get<double>()), q.triangles);
  EXPECT_GT(sent, 0);
  EXPECT_EQ(sent, received);  // every seam vertex a rank needs arrives, and no other
  EXPECT_GT(j["mpi"]["seam_bytes"].get<double>(), 0);
}

// Each rank encodes its own bricks' fragments; rank 0 writes the manifest of all.
TEST(Mpi, PiecesSameBytesForOneTwoThreeRanks) {
  for (const char* mode : {"--plain", "--no-repair"}) {  // (quality mode on 2 ranks only: mpirun takes time)
    SCOPED_TRACE(mode);
    TempDir tmp;
    const std::string common =
        "extract '" + volumes().closed + "' -q --iso 0 --brick 8 --spacing 1 1 1.5 --memory-limit 64M " + mode;
    const auto r = test::run_cli(common + " --pieces -o '" + tmp.file("ref") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_EQ(test::run_cli(common + " -o '" + tmp.file("whole.ply") + "'").exit_code, 0);
    for (int ranks : {1, 2, 3}) {
      if (std::string(mode) != "--plain" && ranks != 2) continue;
      SCOPED_TRACE(ranks);
      const std::string dir = tmp.file("np" + std::to_string(ranks));
      const auto m = run_mpi(ranks, common + " --pieces -o '" + dir + "/'");
      ASSERT_EQ(m.exit_code, 0) << m.err;
      for (const char* f : {"info", "1.index", "1", "segment_properties/info"})
        EXPECT_TRUE(test::read_file(tmp.file("ref/") + f) == test::read_file(dir + "/" + f)) << f;
      EXPECT_EQ(test::list_dir(dir).size(), 4u);  // no temporary left behind
      const std::vector<test::DecodedFragment> fragments = test::read_pieces(dir);
      EXPECT_GT(fragments.size(), 20u);
      const double step = 8.0 / 65535 * 1.5 * std::sqrt(3.0);
      const double moved = std::string(mode) == "--plain" ? step : 0.5 * 1.5 * std::sqrt(3.0);  // --macet-max-move
      test::compare_pieces(fragments, read_mesh(tmp.file("whole.ply")), moved, step);
    }
  }
}

// --pieces streams (mpi/rank_fragments.h): each rank encodes a brick's fragment as the
// stitcher passes the brick on and spools it; what it holds is a piece, a fragment and
// the vertices kept for its later bricks, far less than its part of the mesh (held
// whole before), and the largest fragment is a small share of what it spooled. The
// directory is byte-identical to the single process's for 1, 2 and 3 ranks, in plain
// and quality mode, and in the default mode (the fragments recorded, then encoded once
// repaired), and the ranks' spools add up to the data file.
TEST(Mpi, PiecesAreStreamedBrickByBrick) {
  TempDir tmp;
  const std::string input =
      write_raw(tmp, "torus_96x80x72_float32.raw", test::torus_field({96, 80, 72}, {47.5, 39.2, 35.6}, 28.0, 12.5));
  for (const char* mode : {"--plain", "--no-repair", "--repair"}) {
    SCOPED_TRACE(mode);
    const std::string common = "extract '" + input + "' -q --iso 0 --brick 8 --memory-limit 64M " + std::string(mode);
    const std::string ref = tmp.file(std::string("ref") + mode);
    ASSERT_EQ(test::run_cli(common + " --pieces -o '" + ref + "/'").exit_code, 0);
    const std::size_t data_bytes = test::read_file(ref + "/1").size();
    for (int ranks : {1, 2, 3}) {
      SCOPED_TRACE(ranks);
      TempDir out;
      const std::string dir = out.file("m"), stats = tmp.file("s.json");
      const auto m = run_mpi(ranks, common + " --pieces -o '" + dir + "/' --stats '" + stats + "'");
      ASSERT_EQ(m.exit_code, 0) << m.err;
      for (const char* f : {"info", "1.index", "1", "segment_properties/info"})
        EXPECT_TRUE(test::read_file(ref + "/" + f) == test::read_file(dir + "/" + f)) << f;
      EXPECT_EQ(test::list_dir(out.path()).size(), 1u);
      EXPECT_EQ(test::list_dir(dir).size(), 4u);  // no spool file, no temporary
      const auto j = nlohmann::json::parse(test::read_file(stats));
      double spooled = 0;
      for (const auto& r : j["mpi"]["per_rank"]) {
        const double part = 12 * r["vertices"].get<double>() + 12 * r["triangles"].get<double>();
        const double held = r["held_mesh_bytes"].get<double>(), kept = r["kept_vertex_bytes"].get<double>();
        EXPECT_GT(r["bricks"].get<double>(), 50.0);
        EXPECT_GT(held, 0.0);
        // With the repair pass the runs are slabs of bricks (accel/brick_order.h), whose
        // seam front is a layer of bricks, and the records keep their triangles' cells.
        EXPECT_LT(held, std::string(mode) == "--repair" ? part / 4 : part / 8);
        EXPECT_GT(kept, 0.0);  // seam vertices waited for a later brick
        EXPECT_LE(kept, held);
        EXPECT_GT(r["held_fragment_bytes"].get<double>(), 0.0);
        EXPECT_LT(r["held_fragment_bytes"].get<double>(), r["spooled_bytes"].get<double>() / 20);
        spooled += r["spooled_bytes"].get<double>();
      }
      EXPECT_EQ(spooled, double(data_bytes));
    }
  }
}

// Failures: a non-zero exit code on every rank (mpirun passes it on; 2 for usage and
// input errors unless `any_code`), exactly one message, no output file and no temporary.
void expect_clean_failure(const test::CliResult& r, const TempDir& out_dir, const std::string& needle,
                          bool any_code = false) {
  if (any_code) EXPECT_NE(r.exit_code, 0) << r.err;
  else EXPECT_EQ(r.exit_code, 2) << r.err;
  std::size_t lines = 0;
  for (std::size_t at = r.err.find("edgegroups-mpi:"); at != std::string::npos; at = r.err.find("edgegroups-mpi:", at + 1))
    ++lines;
  EXPECT_EQ(lines, 1u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_TRUE(test::list_dir(out_dir.path()).empty());
}

// The default mode: each rank records its bricks' fragments unrepaired, patches them
// with the pass's changes and encodes them; the ranks' runs are slabs of bricks, so
// their fragments lie apart in the Z-curve order of the data file. Where the pass moves
// vertices at the rank seams (a noisy surface), also under a mirrored and rotated
// direction (triangles wound the other way) and with bricks of a repair tile: the same
// directory as the single process's for 1, 2 and 3 ranks.
TEST(Mpi, PiecesInTheDefaultModeSameBytesForOneTwoThreeRanks) {
  TempDir tmp;
  const std::string noisy = noisy_volume(tmp), header = mirrored_header(tmp);
  const std::vector<std::string> jobs = {"'" + noisy + "' --iso 0 --brick 8 --repair-threshold 0.6",
                                         "'" + header + "' --iso 0.2 --brick 32 --repair-threshold 0.5"};
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    SCOPED_TRACE(jobs[i]);
    const std::string common = "extract " + jobs[i] + " -q --memory-limit 64M --pieces";
    const std::string ref = tmp.file("ref" + std::to_string(i));
    const auto r = test::run_cli(common + " -o '" + ref + "/' --stats '" + tmp.file("ref.json") + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_GT(nlohmann::json::parse(test::read_file(tmp.file("ref.json")))["repair"]["vertices_changed"].get<double>(), 1000.0);
    EXPECT_GT(test::read_pieces(ref).size(), 7u);
    for (int ranks : {1, 2, 3}) {
      SCOPED_TRACE(ranks);
      TempDir out;
      const std::string dir = out.file("m");
      const auto m = run_mpi(ranks, common + " -o '" + dir + "/' --stats '" + out.file("s.json") + "'");
      ASSERT_EQ(m.exit_code, 0) << m.err;
      for (const char* f : {"info", "1.index", "1", "segment_properties/info"})
        EXPECT_TRUE(test::read_file(ref + "/" + f) == test::read_file(dir + "/" + f)) << f;
      EXPECT_EQ(test::list_dir(dir).size(), 4u);  // no spool file, no temporary
      const auto j = nlohmann::json::parse(test::read_file(out.file("s.json")));
      EXPECT_EQ(j["repair"]["vertices_changed"], nlohmann::json::parse(test::read_file(tmp.file("ref.json")))["repair"]["vertices_changed"]);
    }
  }
}

TEST(Mpi, MissingInputAndBadOutputFailOnce) {
  TempDir out;
  expect_clean_failure(run_mpi(3, "extract '" + out.file("none_8x8x8_uint8.raw") + "' -q --iso 1 --plain -o '" +
                                      out.file("m.ply") + "'"),
                       out, "none_8x8x8_uint8.raw");
  expect_clean_failure(run_mpi(2, "extract '" + volumes().closed + "' -q --iso 0 --plain -o '" + out.file("no/m.ply") + "'"),
                       out, "no/m.ply");
  expect_clean_failure(run_mpi(2, "extract '" + volumes().closed + "' -q --iso 0 --plain -o '" + out.file("m.xyz") + "'"),
                       out, "m.xyz");
  // What the format cannot carry, refused as by `edgegroups extract` (tests/test_cli_outputs.cpp).
  expect_clean_failure(run_mpi(2, "extract '" + volumes().closed + "' -q --iso 0 --plain --normals -o '" +
                                      out.file("m.stl") + "'"),
                       out, "STL cannot carry normals (write .ply, .obj, .drc, .glb)");
  expect_clean_failure(run_mpi(2, "extract '" + volumes().closed + "' -q --iso 0 --plain --face-groups -o '" +
                                      out.file("m.obj") + "'"),
                       out, "OBJ cannot carry face groups");
}

// A .vdb with damaged bytes in one of its tile grids (six 64^3 tiles; the damage hits a
// tile only the middle rank reads): that rank fails, yet every rank stops, with one
// message, the failing rank's.
TEST(Mpi, ADamagedBrickOnOneRankStopsEveryRank) {
  TempDir tmp, out;
  const Dims dims{150, 70, 40};
  const std::string raw = write_raw(tmp, "torus_150x70x40_float32.raw", test::torus_field(dims, {74.5, 34.5, 19.5}, 50, 9));
  const std::string vdb = tmp.file("torus.vdb");
  ASSERT_EQ(test::run_cli("brick '" + raw + "' -o '" + vdb + "' --brick 32 --compression zip -q").exit_code, 0);
  expect_same_file(vdb, "--iso 0 --plain", 3);  // intact, it works
  std::string bytes = test::read_file(vdb);
  for (std::size_t i = 13 * bytes.size() / 20; i < 14 * bytes.size() / 20; i += 7) bytes[i] = char(bytes[i] ^ 0x5a);
  test::write_file(vdb, bytes);
  // (Which error the damage makes is OpenVDB's: a decompression error, or a size read
  // from damaged bytes too large to allocate.) In the default mode too, whose ranks
  // then wait for each other's bad cells and the repair chain.
  for (const char* mode : {"--plain", ""}) {
    SCOPED_TRACE(mode);
    const auto r = run_mpi(3, "extract '" + vdb + "' -q --iso 0 " + mode + " -o '" + out.file("m.ply") + "'");
    // (In the default mode's slab order rank 0 holds a damaged brick: no rank prefix.)
    expect_clean_failure(r, out, std::string(mode).empty() ? "corrupt OpenVDB file" : "edgegroups-mpi: rank 1: ", true);
  }
}

// A PLY, OBJ or STL part is streamed, not held: each rank's output path holds at most
// the pipeline's largest piece (a brick's), far less than its part of the mesh, and the
// rank's records went through its spool; the file is still the single process's. In
// the default mode too: the pass's changes are patched into the spool. An STL's facets
// take their corners through the position cache, which holds at most its slots.
void expect_part_streamed(const std::string& ext) {
  for (int ranks : {1, 2, 3})
    for (const char* mode : {"--plain", ""}) {
      SCOPED_TRACE(std::to_string(ranks) + " " + mode);
      TempDir tmp;
      const std::string common = "extract '" + volumes().closed + "' -q --iso 0 --brick 8 --memory-limit 64M " + mode;
      const std::string ref = tmp.file("ref." + ext), out = tmp.file("mpi." + ext);
      ASSERT_EQ(test::run_cli(common + " -o '" + ref + "'").exit_code, 0);
      const auto m = run_mpi(ranks, common + " -o '" + out + "' --stats '" + tmp.file("s.json") + "'");
      ASSERT_EQ(m.exit_code, 0) << m.err;
      EXPECT_TRUE(test::read_file(ref) == test::read_file(out));
      EXPECT_EQ(test::list_dir(tmp.path()).size(), 3u);  // no spool file, no temporary
      const auto j = nlohmann::json::parse(test::read_file(tmp.file("s.json")));
      for (const auto& r : j["mpi"]["per_rank"]) {
        const double part = 12 * r["vertices"].get<double>() + 12 * r["triangles"].get<double>();
        EXPECT_GE(r["spooled_bytes"].get<double>(), part);  // positions and corners, at least
        EXPECT_GT(r["held_mesh_bytes"].get<double>(), 0);
        // (A piece in the default mode carries its cells too; on 3 ranks of this small
        // volume a rank's part is a few bricks' pieces.)
        EXPECT_LT(r["held_mesh_bytes"].get<double>(), std::string(mode) == "--plain" ? part / 8 : part / 3);
        EXPECT_LT(r["seam_held_bytes"].get<double>(), part);
        const double cache = r["position_cache_bytes"].get<double>(), read = r["position_bytes_read"].get<double>();
        if (ext != "stl") {
          EXPECT_EQ(cache + read, 0.0);
          continue;
        }
        // Every corner's position came through the cache: each local vertex's at least once.
        EXPECT_GT(cache, 0.0);
        EXPECT_LE(cache, double(mpi::PositionCache::kSlots * mpi::PositionCache::kBlockVertices * 12));
        EXPECT_GE(read, 12 * r["vertices"].get<double>());
      }
    }
}

TEST(Mpi, PlyPartIsStreamedThroughTheSpool) { expect_part_streamed("ply"); }
TEST(Mpi, ObjPartIsStreamedThroughTheSpool) { expect_part_streamed("obj"); }
TEST(Mpi, StlPartIsStreamedThroughTheSpool) { expect_part_streamed("stl"); }

// A write failure half way through the copy into the job's file (a file size limit set
// before the copy, EG_MPI_TEST_FILE_SIZE_LIMIT, below the file's size but above any spool
// file's: MPI-IO gets EFBIG): every rank exits non-zero, one message, and neither the
// output, nor its temporary, nor a spool file is left.
TEST(Mpi, AWriteFailureMidCopyLeavesNoFile) {
  for (const char* ext : {"ply", "stl", "obj"}) {
    SCOPED_TRACE(ext);
    TempDir ref_dir;
    const std::string common = "extract '" + volumes().closed + "' -q --iso 0 --brick 8 --memory-limit 64M --plain";
    const std::string ref = ref_dir.file(std::string("ref.") + ext);
    ASSERT_EQ(test::run_cli(common + " -o '" + ref + "' --stats '" + ref_dir.file("ref.json") + "'").exit_code, 0);
    const std::size_t size = test::read_file(ref).size();
    const auto vertices = nlohmann::json::parse(test::read_file(ref_dir.file("ref.json")))["vertices"].get<std::size_t>();
    // The largest spool file is one rank's faces (12 bytes a triangle): below this. (An
    // STL has 50 bytes a triangle, an OBJ at least 8 a triangle and 20 a vertex.)
    const std::size_t limit = std::string(ext) == "ply" ? size - 6 * vertices : size / 2;
    for (int ranks : {1, 2, 3}) {
      SCOPED_TRACE(ranks);
      TempDir out;
      const auto r = run_mpi(ranks, common + " -o '" + out.file(std::string("m.") + ext) + "'",
                             "-x EG_MPI_TEST_FILE_SIZE_LIMIT=" + std::to_string(limit) + " ");
      expect_clean_failure(r, out, "cannot write", true);
    }
  }
}

// --pieces: a write failure half way through the ranks' copies of their fragment spools
// into the data file (EG_MPI_TEST_FILE_SIZE_LIMIT below the data file's size; any
// rank's spool is written before): every rank exits non-zero with one message,
// and the directory is left empty (no data file, no temporary, no spool, no manifest).
TEST(Mpi, PiecesWriteFailureMidCopyLeavesNoFile) {
  TempDir ref_dir;
  const std::string common = "extract '" + volumes().closed + "' -q --iso 0 --brick 8 --memory-limit 64M --plain";
  ASSERT_EQ(test::run_cli(common + " --pieces -o '" + ref_dir.file("ref") + "/'").exit_code, 0);
  const std::size_t size = test::read_file(ref_dir.file("ref/1")).size();
  for (int ranks : {1, 2, 3}) {
    SCOPED_TRACE(ranks);
    TempDir out;  // the pieces directory itself: it must be left empty
    const auto r = run_mpi(ranks, common + " --pieces -o '" + out.path() + "/'",
                           "-x EG_MPI_TEST_FILE_SIZE_LIMIT=" + std::to_string(size / 2) + " ");
    expect_clean_failure(r, out, "cannot write", true);
  }
}

// A spool file has no path from the moment it exists, and reads back what was appended.
TEST(MpiSpool, SpoolFileHasNoPathAndReadsBack) {
  TempDir tmp;
  const std::string path = tmp.file(".m.ply.spool");
  mpi::SpoolFile f(path, "cannot write m.ply");
  EXPECT_TRUE(test::list_dir(tmp.path()).empty());
  std::string data(5u << 20, '\0');  // past the append buffer
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = char(i * 131 % 251);
  f.append(data.data(), 1000);
  f.append(data.data() + 1000, data.size() - 1000);
  f.flush();
  EXPECT_EQ(f.size(), data.size());
  std::string back(3000, '\0');
  f.read(data.size() - 3000, back.data(), back.size());
  EXPECT_TRUE(back == data.substr(data.size() - 3000));
  EXPECT_THROW(f.read(data.size() - 10, back.data(), 20), Error);  // past its end
  EXPECT_THROW(mpi::SpoolFile(tmp.file("no/dir/x"), "cannot write x"), Error);
}

// The position cache gives back every record of its file, by any order of indices, with
// few slots: a block read on a miss, never more than its slots held.
TEST(MpiSpool, PositionCacheReadsBackEveryPositionWithFewSlots) {
  TempDir tmp;
  mpi::SpoolFile f(tmp.file(".positions"), "cannot write m.stl");
  constexpr std::size_t kCount = 1000, kBlock = 16, kSlots = 4;
  std::vector<float> truth(3 * kCount);
  for (std::size_t i = 0; i < truth.size(); ++i) truth[i] = float(i) * 0.37f - 11.0f;
  f.append(reinterpret_cast<const char*>(truth.data()), truth.size() * sizeof(float));  // little-endian hosts
  f.flush();
  mpi::PositionCache cache(f, kCount, kBlock, kSlots);
  for (std::size_t i = 0; i < kCount; ++i)  // in order: each block read once
    ASSERT_EQ(std::vector<float>(cache.at(i), cache.at(i) + 3), std::vector<float>(&truth[3 * i], &truth[3 * i + 3])) << i;
  EXPECT_EQ(cache.bytes_read(), 12u * kCount);
  std::mt19937 rng(5);
  for (int k = 0; k < 5000; ++k) {
    const std::size_t i = rng() % kCount;
    const float* p = cache.at(i);
    ASSERT_EQ(std::vector<float>(p, p + 3), std::vector<float>(&truth[3 * i], &truth[3 * i + 3])) << i;
  }
  EXPECT_EQ(cache.held_bytes(), kSlots * kBlock * 12);
  EXPECT_GT(cache.bytes_read(), 12u * kCount);  // misses read their blocks again
}

TEST(MpiPartition, RunsAreContiguousAndBalanced) {
  const std::vector<double> costs = {5, 1, 1, 1, 1, 1, 9, 1, 1, 1, 1, 1};
  for (int ranks = 1; ranks <= 14; ++ranks) {
    const std::vector<std::size_t> b = mpi::balanced_runs(costs, ranks);
    ASSERT_EQ(b.size(), std::size_t(ranks) + 1);
    EXPECT_EQ(b.front(), 0u);
    EXPECT_EQ(b.back(), costs.size());
    for (int r = 0; r < ranks; ++r) {
      ASSERT_LE(b[std::size_t(r)], b[std::size_t(r) + 1]);
      double sum = 0;
      for (std::size_t i = b[std::size_t(r)]; i < b[std::size_t(r) + 1]; ++i) sum += costs[i];
      // Midpoint rule: a run exceeds its share by less than one item (the largest, 9).
      EXPECT_LE(sum, 24.0 / ranks + 9.0) << ranks << " ranks, run " << r;
    }
  }
  EXPECT_EQ(mpi::balanced_runs({1, 1, 1, 1}, 2), (std::vector<std::size_t>{0, 2, 4}));
}

TEST(MpiPartition, NeighboursAreSymmetricAndCoverEverySharedEdge) {
  const Dims dims{45, 38, 29};
  const std::vector<float> field = test::wavy_field(dims);
  const auto source = view_source(test::view_of(field, dims));
  const BrickGrid grid(dims, 8);
  for (BrickOrder kind : {BrickOrder::Morton, BrickOrder::Slabs})
  for (int ranks : {2, 3, 5}) {
    const std::vector<std::uint32_t> order = ordered_active_bricks(grid, compute_brick_ranges(*source, 8), 0.1, kind);
    const mpi::BrickPartition p(grid, order, ranks, kind);
    std::size_t total = 0;
    for (int r = 0; r < ranks; ++r) {
      total += p.bricks_of(r).size();
      for (std::uint32_t b : p.bricks_of(r)) EXPECT_EQ(p.rank_at(p.position(b)), r);
      for (int q : p.neighbours(r)) {
        const std::vector<int> back = p.neighbours(q);
        EXPECT_TRUE(std::find(back.begin(), back.end(), r) != back.end()) << r << " -> " << q;
      }
    }
    EXPECT_EQ(total, order.size());
    // Every grid edge shared by bricks of two ranks joins neighbours.
    for (std::int64_t key = 0; key < 3 * dims[0] * dims[1] * dims[2]; key += 7) {
      const GridEdge e = decode_edge(std::uint64_t(key), dims);
      if (e.p[e.axis] + 1 >= dims[e.axis]) continue;
      std::int64_t bricks[4];
      const int n = grid.edge_bricks(e, bricks);
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < n; ++k) {
          const std::int64_t a = p.position(bricks[i]), c = p.position(bricks[k]);
          if (a < 0 || c < 0 || p.rank_at(a) == p.rank_at(c)) continue;
          const std::vector<int> nb = p.neighbours(p.rank_at(a));
          EXPECT_TRUE(std::find(nb.begin(), nb.end(), p.rank_at(c)) != nb.end());
        }
    }
  }
}

// The repair pass's tile runs cover the tiles in rank order, each rank's starting at its
// first brick's first tile, and a rank's halo lies in the other ranks' active bricks:
// none of its own, and the cells just before its first brick's (in x) when active.
TEST(MpiPartition, RepairTileRunsAndHalos) {
  const Dims dims{45, 38, 61};
  const std::vector<float> field = test::wavy_field(dims);
  const auto source = view_source(test::view_of(field, dims));
  EXPECT_EQ(mpi::repair_halo_brick(8), 8);
  EXPECT_EQ(mpi::repair_halo_brick(64), 16);
  EXPECT_EQ(mpi::repair_halo_brick(24), 12);
  EXPECT_EQ(mpi::repair_halo_brick(17), 17);
  EXPECT_EQ(mpi::repair_step_brick(64), 8);
  EXPECT_EQ(mpi::repair_step_brick(24), 8);
  EXPECT_EQ(mpi::repair_step_brick(12), 12);
  EXPECT_EQ(mpi::repair_step_brick(8), 8);
  EXPECT_EQ(mpi::repair_step_brick(27), 9);
  EXPECT_EQ(mpi::repair_step_brick(17), 17);
  for (std::int64_t brick : {8, 16, 24, 32}) {
    const BrickGrid grid(dims, brick);
    const std::vector<std::uint32_t> order =
        ordered_active_bricks(grid, compute_brick_ranges(*source, brick), 0.1, BrickOrder::Slabs);
    for (int ranks : {1, 2, 3, 7}) {
      SCOPED_TRACE(std::to_string(brick) + " " + std::to_string(ranks));
      const mpi::BrickPartition p(grid, order, ranks, BrickOrder::Slabs);
      const std::vector<std::uint64_t> runs = mpi::repair_tile_runs(p);
      const Dims n = repair_tile_counts(dims);
      ASSERT_EQ(runs.size(), std::size_t(ranks) + 1);
      EXPECT_EQ(runs.front(), 0u);
      EXPECT_EQ(runs.back(), std::uint64_t(n[0] * n[1] * n[2]));
      for (int r = 0; r < ranks; ++r) {
        EXPECT_LE(runs[std::size_t(r)], runs[std::size_t(r) + 1]);
        const std::vector<std::uint32_t> own = p.bricks_of(r);
        const mpi::RepairHalo halo = mpi::repair_halo(p, runs, r);
        ASSERT_EQ(halo.brick, mpi::repair_halo_brick(brick));
        const BrickGrid fine(dims, halo.brick);
        EXPECT_TRUE(std::is_sorted(halo.bricks.begin(), halo.bricks.end()));
        auto coarse = [&](const Dims& cell) {  // the job's brick holding a cell
          Dims c;
          for (int a = 0; a < 3; ++a) c[a] = std::min(cell[a] / brick, grid.counts()[a] - 1);
          return std::uint32_t(grid.index(c));
        };
        for (std::uint32_t f : halo.bricks) {
          const std::uint32_t b = coarse(fine.box(f).lo);
          EXPECT_TRUE(std::find(own.begin(), own.end(), b) == own.end()) << f;
          EXPECT_GE(p.position(b), 0) << f;
        }
        if (ranks == 1) EXPECT_TRUE(halo.bricks.empty());
        if (r == 0 || own.empty()) continue;
        const Dims lo = grid.box(own.front()).lo;
        if (lo[0] == 0) continue;
        const Dims before{lo[0] - 1, lo[1], lo[2]};
        Dims f;
        for (int a = 0; a < 3; ++a) f[a] = std::min(before[a] / halo.brick, fine.counts()[a] - 1);
        if (p.position(coarse(before)) >= 0)
          EXPECT_TRUE(std::binary_search(halo.bricks.begin(), halo.bricks.end(), std::uint32_t(fine.index(f))));
      }
    }
  }
}

// The state one rank hands the next: every field survives the wire; a cut message is
// refused, not read past its end.
TEST(MpiRepairState, RoundTripsAndRefusesATruncatedMessage) {
  mpi::PassState s;
  s.passes = 3;
  s.seconds = 0.25;
  s.pending = {7, 9, 1u << 20};
  s.vertices[42] = {{1, 2, 3}, {1.5f, 2, 3}, {0, 0.6f, 0.8f}};
  s.vertices[43] = {{-1, 0, 0}, {-1, 0.25f, 0}, {1, 0, 0}};
  mpi::PassState::Cell c;
  c.count = 2;
  c.edges = {0, 1, 2, 3, 4, 5};
  c.groups = {7, 9};
  s.cells[1000] = c;
  s.visited = {3, 1000, 1001};
  const std::vector<char> bytes = mpi::encode(s);
  const mpi::PassState t = mpi::decode(bytes);
  EXPECT_FALSE(t.failed);
  EXPECT_EQ(t.passes, 3);
  EXPECT_EQ(t.seconds, 0.25);
  EXPECT_EQ(t.pending, s.pending);
  ASSERT_EQ(t.vertices.size(), 2u);
  EXPECT_EQ(t.vertices.at(42).position, s.vertices[42].position);
  EXPECT_EQ(t.vertices.at(43).original, s.vertices[43].original);
  EXPECT_EQ(t.vertices.at(42).normal, s.vertices[42].normal);
  ASSERT_EQ(t.cells.size(), 1u);
  EXPECT_EQ(t.cells.at(1000).count, 2);
  EXPECT_EQ(t.cells.at(1000).edges, c.edges);
  EXPECT_EQ(t.cells.at(1000).groups, c.groups);
  EXPECT_EQ(t.visited, s.visited);
  EXPECT_THROW(mpi::decode(std::vector<char>(bytes.begin(), bytes.end() - 1)), Error);
  mpi::PassState failed;
  failed.failed = true;
  failed.pending = {1, 2};
  EXPECT_EQ(mpi::encode(failed).size(), 1u);  // a failure carries nothing else
  EXPECT_TRUE(mpi::decode(mpi::encode(failed)).failed);
}

}  // namespace
}  // namespace eg
