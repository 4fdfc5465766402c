#include "bench_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <sstream>
#include <thread>
#include <type_traits>

namespace egbench {

namespace {

[[noreturn]] void usage(const char* program, int status) {
  std::FILE* out = status == 0 ? stdout : stderr;
  std::fprintf(out,
      "usage: %s (--file PATH | --synthetic sphere|gyroid|noisy [--size N|XxYxZ])\n"
      "          [--iso V] [--spacing sx,sy,sz] [--threads T] [--repeat N] [--min-time S]\n"
      "          [--name NAME]"
      " [--table classic|edgegroup|dynamic] [--complement]\n"
      "          [--mode plain|quality|quality-repair] [--displace G] [--macet none|projection|transform|warp]\n"
      "          [--macet-strength F] [--normals] [--repair|--no-repair] [--repair-threshold Q]\n"
      "          [--repair-passes N] [--stats] [--checksum]\n"
      "Extracts the isosurface N times (default 5) and prints one JSON line.\n"
      "  --file PATH       volume read with eg::read_volume (.raw[.gz] named NAME_XxYxZ_TYPE, .nrrd, ...)\n"
      "  --synthetic F     field generated in memory (bench/synthetic_fields.h): sphere and\n"
      "                    gyroid (float32, iso 0), noisy (uint8 CT-like blobs and noise, iso 100.5)\n"
      "  --size            synthetic dims (default 256)\n"
      "  --iso V           isovalue (required for --file; default: the synthetic field's)\n"
      "  --spacing         voxel spacing, overrides the file's\n"
      "  --threads T       worker threads (default 0: all hardware threads)\n"
      "  --repeat N        extractions (default 5); run 1 is cold, best/median over the rest\n"
      "  --min-time S      repeat past N until S seconds of extraction (at most 1000 runs)\n"
      "  --table T         our case table (eg_throughput only; default classic, as VTK)\n"
      "  --mode M          defaults of the extraction options (eg_throughput only):\n"
      "                    plain (default): classic table, linear cut points, no repair;\n"
      "                    quality: dynamic table, --displace 0.3, --macet warp,\n"
      "                    --macet-strength 0.5 (the CLI's quality mode without the repair pass);\n"
      "                    quality-repair (alias repair): quality + --repair (the CLI's default).\n"
      "                    --table and the options below, when given, win over the mode\n"
      "  --displace G      Perlin gain on the cut parameter (0: off)\n"
      "  --macet M         none, projection, transform or warp\n"
      "  --macet-strength F  fraction of the Macet move made\n"
      "  --normals         also compute per-vertex normals\n"
      "  --repair, --no-repair  the repair pass (engine/repair.h) on or off\n"
      "  --repair-threshold Q, --repair-passes N  its threshold and sweep limit\n"
      "  --stats           one more, untimed extraction with eg::ExtractStats, reported\n"
      "  --checksum        FNV-1a hash of the first run's positions, normals and triangles\n"
      "  --complement      (check) extract from the complemented volume, see bench_common.h\n"
      "  --write-volume P  save the loaded (or generated) volume as raw bytes to P and exit\n",
      program);
  std::exit(status);
}

[[noreturn]] void fail(const char* program, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", program, message.c_str());
  usage(program, 2);
}

bool parse_double(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(out);
}

bool parse_int(const std::string& s, long long& out) {
  char* end = nullptr;
  out = std::strtoll(s.c_str(), &end, 10);
  return !s.empty() && end == s.c_str() + s.size();
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  return parts;
}

std::string base_name(const std::string& path) {
  std::string name = path.substr(path.find_last_of('/') == std::string::npos
                                     ? 0 : path.find_last_of('/') + 1);
  for (const char* ext : {".gz", ".raw", ".nrrd", ".nhdr", ".mhd", ".mha"}) {
    const std::size_t n = std::strlen(ext);
    if (name.size() > n && name.compare(name.size() - n, n, ext) == 0) name.resize(name.size() - n);
  }
  return name;
}

std::string format_double(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Prefer the shortest representation that round-trips (140.5, not 140.50000000000000).
  for (int precision = 1; precision <= 17; ++precision) {
    char shorter[64];
    std::snprintf(shorter, sizeof shorter, "%.*g", precision, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}

}  // namespace

Options parse_options(int argc, char** argv, const char* program) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "-h" || arg == "--help") usage(program, 0);
    if (arg == "--complement") {
      o.complement = true;
      continue;
    }
    if (arg == "--normals") {
      o.normals = true;
      continue;
    }
    if (arg == "--stats") {
      o.stats = true;
      continue;
    }
    if (arg == "--checksum") {
      o.checksum = true;
      continue;
    }
    if (arg == "--repair" || arg == "--no-repair") {
      o.repair = arg == "--repair";
      continue;
    }
    if (a + 1 >= argc) fail(program, "missing value for " + arg);
    const std::string value = argv[++a];
    if (arg == "--file") {
      o.file = value;
    } else if (arg == "--synthetic") {
      o.field = parse_field(value);
      if (!o.field) fail(program, "unknown synthetic field '" + value + "'");
    } else if (arg == "--size") {
      std::vector<std::string> parts = split(value, 'x');
      if (parts.size() == 1) parts = {parts[0], parts[0], parts[0]};
      if (parts.size() != 3) fail(program, "bad --size '" + value + "'");
      for (int i = 0; i < 3; ++i) {
        long long n = 0;
        if (!parse_int(parts[i], n) || n < 2) fail(program, "bad --size '" + value + "'");
        o.size[i] = n;
      }
    } else if (arg == "--iso") {
      double v = 0;
      if (!parse_double(value, v)) fail(program, "bad --iso '" + value + "'");
      o.iso = v;
    } else if (arg == "--spacing") {
      std::vector<std::string> parts = split(value, ',');
      eg::Vec3 s{};
      if (parts.size() != 3) fail(program, "bad --spacing '" + value + "'");
      for (int i = 0; i < 3; ++i) {
        if (!parse_double(parts[i], s[i]) || s[i] <= 0) fail(program, "bad --spacing '" + value + "'");
      }
      o.spacing = s;
    } else if (arg == "--threads") {
      long long n = 0;
      if (!parse_int(value, n) || n < 0 || n > 1024) fail(program, "bad --threads '" + value + "'");
      o.threads = static_cast<int>(n);
    } else if (arg == "--repeat") {
      long long n = 0;
      if (!parse_int(value, n) || n < 1 || n > 100000) fail(program, "bad --repeat '" + value + "'");
      o.repeat = static_cast<int>(n);
    } else if (arg == "--min-time") {
      double v = 0;
      if (!parse_double(value, v) || v < 0) fail(program, "bad --min-time '" + value + "'");
      o.min_time = v;
    } else if (arg == "--table") {
      o.table = value;
      o.table_given = true;
    } else if (arg == "--write-volume") {
      o.write_volume = value;
    } else if (arg == "--mode") {
      if (value != "plain" && value != "quality" && value != "quality-repair" && value != "repair")
        fail(program, "bad --mode '" + value + "'");
      o.mode = value == "repair" ? "quality-repair" : value;
    } else if (arg == "--displace") {
      double v = 0;
      if (!parse_double(value, v) || v < 0 || v >= 1) fail(program, "bad --displace '" + value + "'");
      o.displace = v;
    } else if (arg == "--macet") {
      if (value != "none" && value != "projection" && value != "transform" && value != "warp")
        fail(program, "bad --macet '" + value + "'");
      o.macet = value;
    } else if (arg == "--macet-strength") {
      double v = 0;
      if (!parse_double(value, v) || v < 0) fail(program, "bad --macet-strength '" + value + "'");
      o.macet_strength = v;
    } else if (arg == "--repair-threshold") {
      double v = 0;
      if (!parse_double(value, v) || v <= 0 || v > 1) fail(program, "bad --repair-threshold '" + value + "'");
      o.repair_threshold = v;
    } else if (arg == "--repair-passes") {
      long long n = 0;
      if (!parse_int(value, n) || n < 1 || n > 1000) fail(program, "bad --repair-passes '" + value + "'");
      o.repair_passes = static_cast<int>(n);
    } else if (arg == "--name") {
      o.name = value;
    } else {
      fail(program, "unknown option " + arg);
    }
  }
  if (o.file.empty() == !o.field) fail(program, "give exactly one of --file and --synthetic");
  if (!o.file.empty() && !o.iso) fail(program, "--iso is required with --file");
  return o;
}

int resolved_threads(int threads) {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw > 0 ? static_cast<int>(hw) : 1;
}

Input load_input(const Options& o) {
  Input in;
  if (o.field) {
    in.volume = make_field(*o.field, o.size);
    if (o.spacing) in.volume.spacing = *o.spacing;
    in.iso = o.iso.value_or(field_isovalue(*o.field));
    in.name = o.name.empty()
        ? std::string(field_name(*o.field)) + "_" + std::to_string(o.size[0]) + "x" +
              std::to_string(o.size[1]) + "x" + std::to_string(o.size[2]) + "_" +
              eg::voxel_type_name(in.volume.type)
        : o.name;
  } else {
    eg::ReadOptions ro;
    ro.spacing = o.spacing;
    in.volume = eg::read_volume(o.file, ro);
    in.iso = *o.iso;
    in.name = o.name.empty() ? base_name(o.file) : o.name;
  }
  in.view = in.volume.view();
  in.view.validate();
  in.original_iso = in.iso;
  return in;
}

namespace {

template <class T>
void complement_samples(void* data, std::int64_t n) {
  T* v = static_cast<T*>(data);
  for (std::int64_t i = 0; i < n; ++i) {
    if constexpr (std::is_floating_point_v<T>) {
      v[i] = -v[i];
    } else {
      v[i] = static_cast<T>(~v[i]);
    }
  }
}

// The complemented isovalue before the nextafter step: the real-valued image of iso
// under the same map (~v == -1 - v for signed, max - v for unsigned integers).
template <class T>
double complement_value(double iso) {
  if constexpr (std::is_floating_point_v<T>) {
    return -iso;
  } else if constexpr (std::is_signed_v<T>) {
    return -1.0 - iso;
  } else {
    return static_cast<double>(std::numeric_limits<T>::max()) - iso;
  }
}

template <class T>
void complement_typed(Input& in, void* data) {
  complement_samples<T>(data, in.view.voxel_count());
  in.iso = std::nextafter(complement_value<T>(in.iso), std::numeric_limits<double>::infinity());
}

}  // namespace

void complement_in_place(Input& in) {
  if (in.complemented) return;
  in.complemented = true;
  in.original_iso = in.iso;
  void* data = in.volume.bytes.data();
  switch (in.view.type) {
    case eg::VoxelType::UInt8: complement_typed<std::uint8_t>(in, data); break;
    case eg::VoxelType::Int8: complement_typed<std::int8_t>(in, data); break;
    case eg::VoxelType::UInt16: complement_typed<std::uint16_t>(in, data); break;
    case eg::VoxelType::Int16: complement_typed<std::int16_t>(in, data); break;
    case eg::VoxelType::UInt32: complement_typed<std::uint32_t>(in, data); break;
    case eg::VoxelType::Int32: complement_typed<std::int32_t>(in, data); break;
    case eg::VoxelType::Float32: complement_typed<float>(in, data); break;
    case eg::VoxelType::Float64: complement_typed<double>(in, data); break;
  }
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Timing summarize(const std::vector<double>& seconds) {
  Timing t;
  if (seconds.empty()) return t;
  t.cold = seconds.front();
  std::vector<double> warm(seconds.size() > 1 ? seconds.begin() + 1 : seconds.begin(),
                           seconds.end());
  std::sort(warm.begin(), warm.end());
  t.best = warm.front();
  const std::size_t n = warm.size();
  t.median = n % 2 ? warm[n / 2] : 0.5 * (warm[n / 2 - 1] + warm[n / 2]);
  return t;
}

JsonLine& JsonLine::add(const std::string& key, const std::string& value) {
  std::string quoted = "\"";
  for (char c : value) {
    if (c == '"' || c == '\\') {
      quoted += '\\';
      quoted += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      quoted += buf;
    } else {
      quoted += c;
    }
  }
  quoted += '"';
  return add_raw(key, quoted);
}

JsonLine& JsonLine::add(const std::string& key, double value) {
  return add_raw(key, std::isfinite(value) ? format_double(value) : "null");
}

JsonLine& JsonLine::add(const std::string& key, std::int64_t value) {
  return add_raw(key, std::to_string(value));
}

JsonLine& JsonLine::add(const std::string& key, bool value) {
  return add_raw(key, value ? "true" : "false");
}

JsonLine& JsonLine::add_raw(const std::string& key, const std::string& json) {
  fields_.emplace_back(key, json);
  return *this;
}

std::string JsonLine::str() const {
  std::string s = "{";
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    if (i) s += ", ";
    s += "\"" + fields_[i].first + "\": " + fields_[i].second;
  }
  return s + "}";
}

JsonLine result_json(const char* engine, const Input& input, int threads,
                     std::int64_t triangles, std::int64_t vertices, const Runs& r) {
  const std::vector<double>& seconds = r.seconds;
  const Timing t = summarize(seconds);
  const Timing cpu = summarize(r.cpu_seconds);
  const eg::Dims& d = input.view.dims;
  const double voxels = static_cast<double>(input.view.voxel_count());
  auto round6 = [](double s) { return std::round(s * 1e6) / 1e6; };
  std::string runs = "[";
  for (std::size_t i = 0; i < seconds.size(); ++i) {
    runs += (i ? ", " : "") + format_double(round6(seconds[i]));
  }
  runs += "]";
  const eg::Vec3& sp = input.view.spacing;
  JsonLine j;
  j.add("engine", engine)
      .add("volume", input.name)
      .add_raw("dims", "[" + std::to_string(d[0]) + ", " + std::to_string(d[1]) + ", " +
                           std::to_string(d[2]) + "]")
      .add("threads", threads)
      .add("iso", input.original_iso)
      .add("triangles", triangles)
      .add("vertices", vertices)
      .add("seconds_cold", round6(t.cold))
      .add("seconds_best", round6(t.best))
      .add("seconds_median", round6(t.median))
      .add("mvoxels_per_second", t.best > 0 ? std::round(voxels / t.best / 1e6 * 10) / 10 : 0.0)
      .add("cpu_seconds_best", round6(cpu.best))
      .add("cpu_seconds_median", round6(cpu.median))
      .add("type", eg::voxel_type_name(input.view.type))
      .add_raw("spacing", "[" + format_double(sp[0]) + ", " + format_double(sp[1]) + ", " +
                              format_double(sp[2]) + "]")
      .add("repeat", static_cast<int>(seconds.size()))
      .add("complemented", input.complemented);
  if (seconds.size() <= 50) j.add_raw("seconds_all", runs);
  if (input.complemented) j.add("iso_used", input.iso);
  return j;
}

}  // namespace egbench
