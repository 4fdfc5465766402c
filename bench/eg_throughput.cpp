// Throughput of eg::extract (bench/README.md). Prints one JSON line.
//
//   eg_throughput --file data/silicium_98x34x34_uint8.raw.gz --iso 140.5 --threads 1
//   eg_throughput --synthetic gyroid --size 256 --threads 2 --repeat 5
#include "bench_common.h"

#include <edgegroups/edgegroups.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>

int main(int argc, char** argv) {
  const char* program = "eg_throughput";
  const egbench::Options options = egbench::parse_options(argc, argv, program);
  try {
    egbench::Input input = egbench::load_input(options);
    if (options.complement) egbench::complement_in_place(input);

    eg::ExtractOptions eo;
    eo.isovalue = input.iso;
    eo.threads = options.threads;
    eo.normals = false;
    const std::optional<eg::Table> table = eg::parse_table(options.table);
    if (!table) throw std::runtime_error("unknown --table '" + options.table + "'");
    eo.table = *table;
    if (options.mode != "plain") {  // the CLI's default quality mode (tools/cli_extract.cpp)
      eo.table = eg::Table::Dynamic;
      eo.displace = 0.3;
      eo.macet = eg::Macet::Projection;
      eo.macet_strength = 0.5;
      eo.repair = options.mode == "repair";
    }

    egbench::Runs runs;
    std::int64_t triangles = -1, vertices = -1;
    bool consistent = true;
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
      triangles = tri;
      vertices = vert;
      // The mesh is freed here, outside the timed region.
    }

    egbench::JsonLine json = egbench::result_json(
        "edgegroups", input, egbench::resolved_threads(options.threads), triangles, vertices,
        runs);
    json.add("table", eg::table_name(eo.table)).add("mode", options.mode).add("version", eg::version()).add("consistent", consistent);
    std::printf("%s\n", json.str().c_str());
    return consistent ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}
