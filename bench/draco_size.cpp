// File size and write time of one mesh as binary PLY and as Draco at several position
// bits, through eg::write_mesh (bench/draco_report.sh drives it; bench/results/draco.md).
//
// Usage: draco_size MESH OUT_DIR [RUNS [BITS...]]
//   MESH     any mesh eg::read_mesh reads (the report passes an extracted binary PLY)
//   OUT_DIR  where the files are written (and left, for inspection)
//   RUNS     timed writes per format, the median is printed (default 3)
//   BITS     Draco position bits (default 16 12)
// Prints one tab-separated line per format: format, bytes, median seconds, cold seconds
// (the first write), then for .drc the worst position error per axis of a read back.
// "ply-sink" is the same PLY written through mesh_file_sink as one piece: the cost of
// streaming (triangles through a scratch file, header patched at the end).
#include <edgegroups/edgegroups.h>

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace {

// The whole mesh as the one piece of a stream.

// One write_mesh, or with `streamed` the same mesh through mesh_file_sink.
double seconds_of(const std::string& path, const eg::Mesh& mesh, const eg::MeshWriteOptions& options, bool streamed) {
  const auto start = std::chrono::steady_clock::now();
  if (streamed) {
    const auto sink = eg::mesh_file_sink(path, options);
    sink->append(whole_piece(mesh));
    sink->finish();
  } else {
    eg::write_mesh(path, mesh, options);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

long long file_bytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<long long>(st.st_size) : -1;
}

// [min, max] of coordinate k over all vertices.
std::pair<float, float> range(const eg::Mesh& m, int k) {
  float lo = INFINITY, hi = -INFINITY;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    lo = std::min(lo, m.positions[3 * v + k]);
    hi = std::max(hi, m.positions[3 * v + k]);
  }
  return {lo, hi};
}

// Draco renumbers vertices: compare bounding boxes of the read-back mesh, a cheap
// check that the file holds the same geometry (tests/test_draco.cpp checks per vertex).
double bounding_box_error(const eg::Mesh& a, const eg::Mesh& b) {
  double worst = 0;
  for (int k = 0; k < 3; ++k) {
    const auto ra = range(a, k), rb = range(b, k);
    worst = std::max({worst, std::abs(double(ra.first) - rb.first), std::abs(double(ra.second) - rb.second)});
  }
  return worst;
}

void report(const std::string& format, const std::string& path, const eg::Mesh& mesh,
            const eg::MeshWriteOptions& options, int runs, bool check, bool streamed = false) {
  std::vector<double> times;
  for (int r = 0; r < runs; ++r) times.push_back(seconds_of(path, mesh, options, streamed));
  const double cold = times.front();
  std::sort(times.begin(), times.end());
  std::printf("%s\t%lld\t%.4f\t%.4f", format.c_str(), file_bytes(path), times[times.size() / 2], cold);
  if (check) std::printf("\t%.3g", bounding_box_error(mesh, eg::read_mesh(path)));
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MESH OUT_DIR [RUNS [BITS...]]\n", argv[0]);
    return 2;
  }
  try {
    const eg::Mesh mesh = eg::read_mesh(argv[1]);
    const std::string out = argv[2];
    const int runs = argc > 3 ? std::max(1, std::atoi(argv[3])) : 3;
    std::vector<int> bits;
    for (int i = 4; i < argc; ++i) bits.push_back(std::atoi(argv[i]));
    if (bits.empty()) bits = {16, 12};
    std::printf("mesh\t%zu vertices\t%zu triangles\n", mesh.vertex_count(), mesh.triangle_count());
    report("ply", out + "/mesh.ply", mesh, {}, runs, false);
    report("ply-sink", out + "/streamed.ply", mesh, {}, runs, false, true);
    for (const int b : bits) {
      eg::MeshWriteOptions options;
      options.draco_bits = b;
      report("drc" + std::to_string(b), out + "/mesh" + std::to_string(b) + ".drc", mesh, options, runs, true);
    }
  } catch (const eg::Error& e) {
    std::fprintf(stderr, "draco_size: %s\n", e.what());
    return 2;
  }
}
