// Throughput of eg::extract (bench/README.md). Prints one JSON line.
//
//   eg_throughput --file data/silicium_98x34x34_uint8.raw.gz --iso 140.5 --threads 1
//   eg_throughput --synthetic gyroid --size 256 --threads 2 --repeat 5
//   eg_throughput --file ... --iso 49.5 --mode quality-repair --threads 2 --stats
#include "bench_common.h"

#include <edgegroups/edgegroups.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>

namespace {

// FNV-1a over the bytes of the positions, normals and triangles (--checksum): equal
// meshes, bit for bit, across builds, thread counts or modes.
std::uint64_t mesh_checksum(const eg::Mesh& m) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  mix(m.positions.data(), m.positions.size() * sizeof(float));
  mix(m.normals.data(), m.normals.size() * sizeof(float));
  mix(m.triangles.data(), m.triangles.size() * sizeof(std::uint32_t));
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  const char* program = "eg_throughput";
  const egbench::Options options = egbench::parse_options(argc, argv, program);
  try {
    egbench::Input input = egbench::load_input(options);
    if (options.complement) egbench::complement_in_place(input);
    if (!options.write_volume.empty()) {  // e.g. the noisy field for the CLI
      std::FILE* f = std::fopen(options.write_volume.c_str(), "wb");
      const std::size_t bytes = std::size_t(input.view.voxel_count()) * eg::voxel_size(input.view.type);
      const bool ok = f && std::fwrite(input.view.data, 1, bytes, f) == bytes;
      if (f) std::fclose(f);
      if (!ok) throw std::runtime_error("cannot write " + options.write_volume);
      return 0;
    }

    // --mode picks the library's preset, as the CLI's quality mode and --plain do
    // (eg::ExtractOptions::quality / plain); options given explicitly win.
    eg::ExtractOptions eo = options.mode == "plain" ? eg::ExtractOptions::plain(input.iso)
                                                    : eg::ExtractOptions::quality(input.iso);
    eo.repair = options.mode != "plain" && options.mode != "quality";
    eo.threads = options.threads;
    eo.normals = options.normals;
    if (options.table_given) {
      const std::optional<eg::Table> table = eg::parse_table(options.table);
      if (!table) throw std::runtime_error("unknown --table '" + options.table + "'");
      eo.table = *table;
    }
    if (options.displace) eo.displace = *options.displace;
    if (options.macet) {
      const std::optional<eg::Macet> macet = eg::parse_macet(*options.macet);
      if (!macet) throw std::runtime_error("unknown --macet '" + *options.macet + "'");
      eo.macet = *macet;
    }
    if (options.macet_strength) eo.macet_strength = *options.macet_strength;
    if (options.repair) eo.repair = *options.repair;
    if (options.repair_threshold) eo.repair_threshold = *options.repair_threshold;
    if (options.repair_passes) eo.repair_passes = *options.repair_passes;
    const std::string macet = eg::macet_name(eo.macet);

    egbench::Runs runs;
    std::int64_t triangles = -1, vertices = -1;
    bool consistent = true;
    std::uint64_t checksum = 0;
    double total = 0.0;
    for (int r = 0; egbench::another_run(options, r, total); ++r) {
      const double c0 = egbench::process_cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      eg::Mesh mesh = eg::extract(input.view, eo);
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = egbench::process_cpu_seconds();
      runs.seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
      total += runs.seconds.back();
      runs.cpu_seconds.push_back(c1 - c0);
      const auto tri = static_cast<std::int64_t>(mesh.triangle_count());
      const auto vert = static_cast<std::int64_t>(mesh.vertex_count());
      if (r > 0 && (tri != triangles || vert != vertices)) consistent = false;
      if (r == 0 && options.checksum) checksum = mesh_checksum(mesh);
      triangles = tri;
      vertices = vert;
      // The mesh is freed here, outside the timed region.
    }

    egbench::JsonLine json = egbench::result_json(
        "edgegroups", input, egbench::resolved_threads(options.threads), triangles, vertices,
        runs);
    json.add("table", eg::table_name(eo.table))
        .add("mode", options.mode)
        .add("displace", eo.displace)
        .add("macet", macet)
        .add("macet_strength", eo.macet_strength)
        .add("normals", eo.normals)
        .add("repair", eo.repair);
    if (eo.repair) {
      json.add("repair_threshold", eo.repair_threshold).add("repair_passes_max", eo.repair_passes);
    }
    if (options.stats) {
      // One more extraction, not timed, with eg::ExtractStats: what the guards and the
      // repair pass did (the pass's own time is part of the timed runs too), and the
      // mesh's quality.
      eg::ExtractStats st;
      const auto s0 = std::chrono::steady_clock::now();
      eg::Mesh mesh = eg::extract(input.view, eo, &st);
      const double s1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
      json.add("stats_run_seconds", std::round(s1 * 1e6) / 1e6)
          .add("vertices_moved", st.vertices_moved)
          .add("flat_gradients", st.flat_gradients)
          .add("repair_vertices_changed", st.repair.vertices_changed)
          .add("repair_sweeps", st.repair.passes)
          .add("repair_seconds", std::round(st.repair.seconds * 1e6) / 1e6);
      // The worst radius ratio, as `edgegroups extract --stats` reports it (quality.min).
      const eg::QualityReport report = eg::measure_quality(mesh);
      json.add("quality_min", report.min).add("quality_p01", report.p01);
    }
    if (options.checksum) {
      char hex[17];
      std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(checksum));
      json.add("checksum", hex);
    }
    json.add("version", eg::version()).add("consistent", consistent);
    std::printf("%s\n", json.str().c_str());
    return consistent ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}
