// Shared by the throughput benchmarks: command line, input loading, timing statistics
// and the one-line JSON result (bench/README.md).
#pragma once

#include "synthetic_fields.h"

#include <edgegroups/edgegroups.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace egbench {

struct Options {
  std::string file;                  // --file PATH (read with eg::read_volume)
  std::optional<Field> field;        // --synthetic sphere|gyroid|noisy
  eg::Dims size{256, 256, 256};      // --size N or XxYxZ (synthetic only)
  std::optional<double> iso;         // --iso V (default: the synthetic field's own)
  std::optional<eg::Vec3> spacing;   // --spacing sx,sy,sz (overrides the file's)
  int threads = 0;                   // --threads T (0: all hardware threads)
  int repeat = 5;                    // --repeat N (>= 1)
  double min_time = 0.0;             // --min-time S: keep repeating until S seconds
                                     // of extraction (at most kMaxRepeat runs)
  std::string name;                  // --name NAME (default: from file or field)
  std::string table = "classic";     // --table classic|edgegroup|dynamic (ours only)
  bool table_given = false;          // --table was given (it wins over --mode)
  // --mode plain|quality|quality-repair (ours only; "repair" is an alias of
  // quality-repair): the defaults of the options below. plain: plain MC (classic table,
  // linear cut points, no repair). quality: what `edgegroups extract` does without
  // --repair's pass (tools/cli_extract.cpp ExtractArgs: dynamic table, gain 0.3, Macet
  // projection, strength 0.5). quality-repair: quality + the repair pass (engine/repair.h),
  // the CLI's default. Options given explicitly win, as in the CLI.
  std::string mode = "plain";
  std::optional<double> displace;        // --displace G (Perlin gain; 0: off)
  std::optional<std::string> macet;      // --macet none|projection|transform
  std::optional<double> macet_strength;  // --macet-strength F
  std::optional<bool> repair;            // --repair / --no-repair
  std::optional<double> repair_threshold;  // --repair-threshold Q
  std::optional<int> repair_passes;      // --repair-passes N
  bool normals = false;              // --normals (per-vertex normals, ours only)
  bool stats = false;                // --stats: one more, untimed run with eg::ExtractStats
  bool checksum = false;             // --checksum: hash of the first run's mesh (ours only)
  bool complement = false;           // --complement (a check, see complement_in_place)
  std::string write_volume;          // --write-volume PATH: save the input as raw bytes and exit
};

inline constexpr int kMaxRepeat = 1000;

// Whether to start run number `done` (0-based), after `total_seconds` of extraction.
inline bool another_run(const Options& o, int done, double total_seconds) {
  return done < o.repeat || (total_seconds < o.min_time && done < kMaxRepeat);
}

// Parses argv; prints usage and exits (status 0 for --help, 2 on error).
Options parse_options(int argc, char** argv, const char* program);

// The resolved thread count we report: threads, or the hardware count for 0.
int resolved_threads(int threads);

// The volume to extract from: read from --file or generated (--synthetic). `view`
// points into `volume`.
struct Input {
  std::string name;
  double iso = 0.0;            // the isovalue to extract at
  bool complemented = false;   // complement_in_place was applied
  double original_iso = 0.0;   // the isovalue asked for (reported as "iso")
  eg::Volume volume;
  eg::VolumeView view;
};
Input load_input(const Options& options);

// Replaces every sample v by its complement w (~v for integer types, -v for floats) and
// the isovalue by the smallest value above the complemented isovalue, so that
// "w >= new iso" holds exactly when "v < iso". A peer whose case bit means "above"
// (VTK) then sees the same cell cases as our "below" convention, equal samples
// included: its triangle count must equal ours. Used only as a correctness check.
void complement_in_place(Input& input);

// Times of the runs, in order. Run 1 is "cold"; best and median are over the warm runs
// (2..N), or over run 1 when N == 1.
struct Timing {
  double cold = 0.0;
  double best = 0.0;
  double median = 0.0;
};
Timing summarize(const std::vector<double>& seconds);

// CPU time (user + system, all threads) of this process so far, in seconds.
double process_cpu_seconds();

// Wall and CPU time of each run, in order.
struct Runs {
  std::vector<double> seconds;
  std::vector<double> cpu_seconds;
};

// A flat JSON object printed on one line, keys in insertion order.
class JsonLine {
 public:
  JsonLine& add(const std::string& key, const std::string& value);
  JsonLine& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
  JsonLine& add(const std::string& key, double value);
  JsonLine& add(const std::string& key, std::int64_t value);
  JsonLine& add(const std::string& key, int value) { return add(key, static_cast<std::int64_t>(value)); }
  JsonLine& add(const std::string& key, std::size_t value) {
    return add(key, static_cast<std::int64_t>(value));
  }
  JsonLine& add(const std::string& key, bool value);
  JsonLine& add_raw(const std::string& key, const std::string& json);
  std::string str() const;

 private:
  std::vector<std::pair<std::string, std::string>> fields_;
};

// The fields common to both engines, in the documented order:
// engine, volume, dims, threads, iso, triangles, vertices, seconds_cold, seconds_best,
// seconds_median, mvoxels_per_second; then cpu_seconds_best, cpu_seconds_median (CPU
// time of the warm runs, summed over threads), type, spacing, repeat, complemented,
// iso_used (when complemented), seconds_all (every run, when repeat <= 50). Engines
// append their own extras after these.
JsonLine result_json(const char* engine, const Input& input, int threads,
                     std::int64_t triangles, std::int64_t vertices, const Runs& runs);

}  // namespace egbench
