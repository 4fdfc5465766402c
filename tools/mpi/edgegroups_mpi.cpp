// The `edgegroups-mpi` executable: `edgegroups extract` over the ranks of an MPI job
// (mpirun -np N edgegroups-mpi extract IN -o OUT ...), with the extract flags
// (tools/cli_extract_args.h). Parsing, error reporting on rank 0, the report; the work
// is mpi/distributed_extract.h.
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"
#include "mpi/agreement.h"
#include "mpi/distributed_extract.h"
#include "tools/cli.h"
#include "tools/cli_byte_size.h"
#include "tools/cli_extract_args.h"
#include "tools/cli_report.h"

namespace eg::cli {
namespace {

nlohmann::json rank_json(const mpi::RankReport& r) {
  return {{"bricks", r.bricks},
          {"estimated_cost", r.estimated_cost},
          {"vertices", r.vertices},
          {"triangles", r.triangles},
          {"bytes_read", r.bytes_read},
          {"file_bytes_read", r.file_bytes_read},
          {"range_bytes_read", r.range_bytes_read},
          {"neighbours", r.neighbours},
          {"seam_pairs_sent", r.seam_pairs_sent},
          {"seam_pairs_received", r.seam_pairs_received},
          {"seam_bytes_sent", r.seam_bytes_sent},
          {"seam_bytes_received", r.seam_bytes_received},
          {"halo_bricks", r.halo_bricks},
          {"halo_bytes_read", r.halo_bytes_read},
          {"halo_file_bytes_read", r.halo_file_bytes_read},
          {"repair_bytes_sent", r.repair_bytes_sent},
          {"repair_bytes_received", r.repair_bytes_received},
          {"repair_steps", r.repair_steps},
          {"repair_step_held_bytes", r.repair_step_held_bytes},
          {"threads", r.threads},
          {"max_rss_bytes", r.max_rss_bytes},
          {"held_mesh_bytes", r.held_mesh_bytes},
          {"seam_held_bytes", r.seam_held_bytes},
          {"spooled_bytes", r.spooled_bytes},
          {"position_cache_bytes", r.position_cache_bytes},
          {"position_bytes_read", r.position_bytes_read},
          {"held_fragment_bytes", r.held_fragment_bytes},
          {"kept_vertex_bytes", r.kept_vertex_bytes},
          {"seconds", {{"ranges", r.ranges_seconds},
                       {"extract", r.extract_seconds},
                       {"repair", r.repair_seconds},
                       {"weld", r.weld_seconds},
                       {"write", r.write_seconds},
                       {"total", r.seconds}}}};
}

// The JSON of --stats: the counts, the bricks, and per rank what it did; load_balance
// is the slowest rank's extraction time over the mean.
std::string report_json(const mpi::DistributedReport& r) {
  nlohmann::json ranks = nlohmann::json::array();
  double most = 0, sum = 0, seam = 0;
  for (const mpi::RankReport& k : r.ranks) {
    ranks.push_back(rank_json(k));
    most = std::max(most, k.extract_seconds);
    sum += k.extract_seconds;
    seam += k.seam_bytes_sent;
  }
  const double mean = r.ranks.empty() ? 0.0 : sum / double(r.ranks.size());
  nlohmann::json j = {{"triangles", r.triangles},
                      {"vertices", r.vertices},
                      {"timing", {{"seconds", r.seconds}}},
                      {"bricks", {{"brick", r.brick}, {"count", r.bricks}, {"active", r.active_bricks},
                                  {"stored_ranges", r.stored_ranges}}},
                      {"mpi", {{"ranks", r.ranks.size()},
                               {"load_balance", mean > 0 ? most / mean : 1.0},
                               {"seam_bytes", seam},
                               {"per_rank", ranks}}}};
  if (r.repair)  // as `edgegroups extract --stats` reports the pass (io/report_json.cpp)
    j["repair"] = {{"vertices_changed", r.repair->vertices_changed},
                   {"passes", r.repair->passes},
                   {"seconds", r.repair->seconds},
                   {"foldovers", r.repair->foldovers}};
  return j.dump(2) + "\n";
}

int run_extract(const ExtractArgs& a, const CLI::App& cmd, int rank) {
  if (cmd.count("--iso") == 0) throw Error(ErrorCode::InvalidArgument, "--iso is required");
  if (a.iso_texts.size() > 1) throw Error(ErrorCode::InvalidArgument, "edgegroups-mpi takes one isovalue");
  mpi::DistributedJob job;
  job.input = a.input;
  job.output = a.output;
  job.read = read_options(a.volume);
  job.options = extract_options(a, cmd);
  job.write.draco_bits = a.draco_bits;
  job.pieces = a.pieces;
  job.memory_limit = a.memory_limit.empty() ? 0 : parse_byte_size(a.memory_limit);
  if (cmd.count("--brick")) job.brick = a.brick;
  if (!a.stats.empty()) job.rank0_files.push_back(a.stats);
  const mpi::DistributedReport report = mpi::extract_distributed(MPI_COMM_WORLD, job);
  if (rank != 0) return kExitOk;
  if (!a.stats.empty()) write_text_file(a.stats, report_json(report));
  if (!a.quiet)
    std::cout << "wrote " << a.output << ": " << report.triangles << " triangles, " << report.vertices
              << " vertices, " << report.ranks.size() << " ranks, " << report.active_bricks << " of "
              << report.bricks << " bricks of " << report.brick << "^3, " << report.seconds << " s\n";
  return kExitOk;
}

}  // namespace
}  // namespace eg::cli

int main(int argc, char** argv) {
  using namespace eg::cli;
  MPI_Init(&argc, &argv);
  // An exception that escapes, or any other way to std::terminate, must not leave the
  // other ranks waiting.
  std::set_terminate([] { eg::mpi::abort_job(MPI_COMM_WORLD, "terminated"); });
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  CLI::App app{"edgegroups-mpi: `edgegroups extract` distributed over the ranks of an MPI job\n"
               "(mpirun -np N edgegroups-mpi extract INPUT -o OUT [extract flags]).",
               "edgegroups-mpi"};
  app.set_version_flag("--version", std::string("edgegroups-mpi ") + eg::version());
  app.require_subcommand(1);
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* cmd = app.add_subcommand("extract", "Extract an isosurface over MPI ranks into one welded mesh file");
  cmd->footer(
      "Every rank reads only its bricks (a contiguous run of the active bricks, in Morton order,\n"
      "or in slabs with the repair pass, balanced by an estimated cost) and their halos; seam\n"
      "vertices are welded between neighbouring ranks. The file equals `edgegroups extract\n"
      "--memory-limit ...` byte for byte (same flags). .ply, .obj and .stl are written collectively\n"
      "with MPI-IO, each rank streaming its part; .drc and .glb are gathered to rank 0. Every\n"
      "mode of cube cells: with the repair pass (the default mode) the ranks repair one after\n"
      "another, each its run of repair tiles (re-extracting the bricks of other ranks they\n"
      "reach), handing the pass's changes on point to point.\n"
      "--pieces (with --no-repair or --plain): OUT is a neuroglancer directory, each rank\n"
      "encoding its own bricks' fragments (the same bytes as `edgegroups extract --pieces`).\n"
      "--memory-limit is per rank. --stats: counts, bricks, the repair pass and per-rank figures\n"
      "(no quality report: run `edgegroups quality OUT`).\n"
      "Exit codes: 0 success, 2 usage or input error, 1 internal error, on every rank.");
  add_extract_flags(cmd, *args);
  int code = kExitOk;
  try {
    app.parse(argc, argv);
    code = run_extract(*args, *cmd, rank);
  } catch (const CLI::ParseError& e) {
    // Every rank parses the same arguments: rank 0 speaks for all.
    if (rank == 0) {
      if (e.get_exit_code() == 0) app.exit(e);
      else std::cerr << "edgegroups-mpi: " << e.what() << " (see --help)\n";
    }
    code = e.get_exit_code() == 0 ? kExitOk : kExitUsage;
  } catch (const eg::Error& e) {
    // The same agreed error on every rank (mpi/agreement.h), or one every rank met alike.
    if (rank == 0) std::cerr << "edgegroups-mpi: " << e.what() << "\n";
    code = e.code() == eg::ErrorCode::Internal ? kExitFailure : kExitUsage;
  }
  MPI_Finalize();
  return code;
}
