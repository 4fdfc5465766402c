// The measured cost of each active brick (bench/results/scaling.md, "which estimate
// balances the ranks"): every active brick extracted alone, as a run of one brick
// (accel/pipeline.h), one thread, into a sink that only counts, and its CPU time beside
// the estimates a rank can compute before extracting (from the brick grid and the brick
// ranges every rank has). bench/brick_cost_balance.py reads the CSV it prints.
//
//   eg_brick_costs --file bonsai_256x256x256_uint8.raw.gz --iso 49.5 --brick 32 --mode plain
//
// --mode plain | quality: the CLI's --plain and its default kernels with --no-repair. The
// default mode's repair pass is not measured: it runs over the whole welded mesh (in
// core or in a window of slabs, out of core) with its neighbours' cells, not per brick.
//
// Columns: brick (index in the grid), position (in the Morton order), seconds (process CPU
// time, user + system, best of --repeat passes over all the bricks; with one thread the pipeline's helper threads are
// idle, but their time is counted too), triangles, vertices (the brick's, welded within
// it), samples, estimate (mpi::brick_cost), min, max (the brick range), width (max - min),
// centre (1 - |2 (iso - min) / width - 1|: 1 when the isovalue is mid-range, 0 at an end).
// File bytes per brick are not printed: a raw file's are the samples times the voxel
// size (the estimate has them), and a .vdb's tiles are shared by the bricks reading
// them through the tile cache, so a brick's bytes are not its own.
#include <edgegroups/edgegroups.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "accel/brick_order.h"
#include "accel/pipeline.h"
#include "engine/brick_grid.h"
#include "engine/brick_ranges.h"
#include "mpi/partition.h"

namespace {

constexpr const char* kUsage =
    "usage: eg_brick_costs --file VOLUME --iso VALUE [--brick 32] [--mode plain|quality]\n"
    "                      [--repeat 3] [--every 1] [--in-memory]\n"
    "  one CSV row per active brick (Morton order; --every K: every K-th only);\n"
    "  --in-memory: read the volume into memory first (always for .gz), so that the\n"
    "  page cache (another process evicting the file) does not enter the times\n";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "eg_brick_costs: %s (--help: usage)\n", message.c_str());
  std::exit(2);
}

double number(const char* text, const char* flag) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno != 0 || !std::isfinite(v))
    usage_error(std::string("bad value for ") + flag + ": '" + text + "'");
  return v;
}

struct Args {
  std::string file;
  std::optional<double> iso;
  std::int64_t brick = 32;
  std::string mode = "plain";
  int repeat = 3;
  std::int64_t every = 1;
  bool in_memory = false;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (flag == "--in-memory") {
      a.in_memory = true;
      continue;
    }
    if (i + 1 >= argc) usage_error("missing value for " + flag);
    const char* v = argv[++i];
    if (flag == "--file") a.file = v;
    else if (flag == "--iso") a.iso = number(v, "--iso");
    else if (flag == "--brick") a.brick = std::int64_t(number(v, "--brick"));
    else if (flag == "--mode") a.mode = v;
    else if (flag == "--repeat") a.repeat = int(number(v, "--repeat"));
    else if (flag == "--every") a.every = std::int64_t(number(v, "--every"));
    else usage_error("unknown option " + flag);
  }
  if (a.file.empty() || !a.iso) usage_error("--file and --iso are required");
  if (a.mode != "plain" && a.mode != "quality") usage_error("--mode must be plain or quality");
  if (a.repeat < 1 || a.every < 1 || a.brick < 1) usage_error("--repeat, --every and --brick must be positive");
  return a;
}

// Counts what reaches it; keeps nothing.
class CountingSink final : public eg::MeshSink {
 public:
  void append(const eg::MeshPiece& piece) override {
    triangles += piece.triangle_count;
    vertices += piece.vertex_count;
  }
  void finish() override {}
  std::uint64_t triangles = 0, vertices = 0;
};

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  try {
    // A gzip-compressed volume cannot be read box by box: it is decoded into memory once,
    // as any volume with --in-memory.
    const bool gzipped = args.file.size() > 3 && args.file.compare(args.file.size() - 3, 3, ".gz") == 0;
    const bool in_memory = args.in_memory || gzipped;
    const eg::Volume volume = in_memory ? eg::read_volume(args.file) : eg::Volume{};
    const std::unique_ptr<eg::VolumeSource> source =
        in_memory ? eg::view_source(volume.view()) : eg::open_volume_source(args.file);
    const eg::BrickGrid grid(source->info().dims, args.brick);
    const std::optional<eg::BrickRanges> stored = source->stored_ranges(args.brick);
    const eg::BrickRanges ranges = stored ? *stored : eg::compute_brick_ranges(*source, args.brick);
    const std::vector<std::uint32_t> order = eg::ordered_active_bricks(grid, ranges, *args.iso);

    // The CLI's presets (eg::ExtractOptions::plain / quality), without the repair pass.
    eg::ExtractOptions options =
        args.mode == "plain" ? eg::ExtractOptions::plain(*args.iso) : eg::ExtractOptions::quality(*args.iso);
    options.repair = false;
    options.threads = 1;
    eg::BrickOptions bricks;
    bricks.brick = args.brick;
    bricks.measure = false;

    // Each pass extracts every brick once and a brick keeps its best pass: a burst of
    // load on the machine (which slows the CPU time too, through the shared caches)
    // then costs one pass over a few bricks, not every repeat of the same bricks.
    std::vector<std::uint32_t> picked;
    for (std::size_t p = 0; p < order.size(); p += std::size_t(args.every)) picked.push_back(order[p]);
    std::vector<double> best(picked.size(), std::numeric_limits<double>::infinity());
    std::vector<CountingSink> counted(picked.size());
    for (int r = 0; r < args.repeat; ++r)
      for (std::size_t i = 0; i < picked.size(); ++i) {
        const std::vector<std::uint32_t> one{picked[i]};
        CountingSink sink;
        const double t0 = cpu_seconds();
        eg::extract_brick_run(*source, options, bricks, eg::BrickRun{&one}, sink);
        best[i] = std::min(best[i], cpu_seconds() - t0);
        counted[i] = sink;
      }

    std::printf("brick,position,seconds,triangles,vertices,samples,estimate,min,max,width,centre\n");
    for (std::size_t i = 0; i < picked.size(); ++i) {
      const std::uint32_t brick = picked[i];
      const eg::BrickBox b = grid.box(brick);
      const double samples =
          double(b.hi[0] - b.lo[0] + 1) * double(b.hi[1] - b.lo[1] + 1) * double(b.hi[2] - b.lo[2] + 1);
      const double lo = ranges.min[brick], hi = ranges.max[brick];
      const double width = hi - lo;
      const double centre = width > 0.0 ? 1.0 - std::fabs(2.0 * (*args.iso - lo) / width - 1.0) : 0.0;
      std::printf("%u,%zu,%.9f,%llu,%llu,%.0f,%.1f,%.9g,%.9g,%.9g,%.6f\n", brick, i * std::size_t(args.every), best[i],
                  static_cast<unsigned long long>(counted[i].triangles),
                  static_cast<unsigned long long>(counted[i].vertices), samples, eg::mpi::brick_cost(grid, brick), lo,
                  hi, width, centre);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "eg_brick_costs: %s\n", e.what());
    return 2;
  }
}
