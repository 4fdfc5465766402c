#include "mpi/rank_repair.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <iterator>
#include <limits>
#include <memory>
#include <string>

#include "accel/source_field.h"
#include "engine/cube.h"
#include "engine/extract_options.h"
#include "engine/grid_keys.h"
#include "engine/repair.h"
#include "engine/repair_cells.h"
#include "mpi/agreement.h"
#include "mpi/repair_state.h"

namespace eg::mpi {
namespace {

constexpr int kForwardTag = 17101, kBackTag = 17102;
// Bricks (of repair_step_brick's grid) the fold-over count extracts at once.
constexpr std::size_t kFoldBatch = 256;

// Point to point; a transfer that breaks leaves the peer waiting, so it ends the job.
void send_state(MPI_Comm comm, int to, int tag, const PassState& s, RankRepairReport& report) {
  std::vector<char> bytes = encode(s);
  if (bytes.size() > std::size_t(std::numeric_limits<int>::max())) abort_job(comm, "repair chain: a message over 2 GiB");
  if (MPI_Send(bytes.data(), int(bytes.size()), MPI_BYTE, to, tag, comm) != MPI_SUCCESS)
    abort_job(comm, "repair chain: a send failed");
  report.bytes_sent += double(bytes.size());
}

PassState receive_state(MPI_Comm comm, int from, int tag, RankRepairReport& report) {
  MPI_Status status;
  int count = 0;
  if (MPI_Probe(from, tag, comm, &status) != MPI_SUCCESS || MPI_Get_count(&status, MPI_BYTE, &count) != MPI_SUCCESS)
    abort_job(comm, "repair chain: a receive failed");
  std::vector<char> bytes(static_cast<std::size_t>(count));
  if (MPI_Recv(bytes.data(), count, MPI_BYTE, from, tag, comm, MPI_STATUS_IGNORE) != MPI_SUCCESS)
    abort_job(comm, "repair chain: a receive failed");
  report.bytes_received += double(count);
  try {
    return decode(bytes);
  } catch (const Error& e) {
    abort_job(comm, e.what());
  }
}

// A part of the job's mesh in the kernels' frame, keyed: the bricks a step reaches,
// extracted again, or a rank's own mesh held whole.
class Region {
 public:
  Region(Mesh& mesh, Buffer<std::uint64_t>& edges, Buffer<std::uint64_t>& cells, const SampleField& field,
         double isovalue)
      : mesh_(mesh), edges_(edges), cells_(cells), field_(field), iso_(isovalue) {}

  RepairMesh& target() {
    if (!target_) target_ = keyed_repair_mesh(mesh_, edges_, cells_, field_, iso_);
    return *target_;
  }

  // The pass's changes so far, where they meet this part.
  void apply(const PassState& s) {
    if (!s.vertices.empty())
      for (std::size_t v = 0; v < edges_.size(); ++v) {
        const auto it = s.vertices.find(edges_[v]);
        if (it == s.vertices.end()) continue;
        const PassState::Vertex& logged = it->second;
        std::copy(logged.position.begin(), logged.position.end(), mesh_.positions.data() + 3 * v);
        if (!mesh_.normals.empty()) std::copy(logged.normal.begin(), logged.normal.end(), mesh_.normals.data() + 3 * v);
      }
    // The logged cells this part has: looked up by the state's cells when they are few,
    // else by this part's (a step's part is small, the state of a busy pass large).
    if (s.cells.size() <= cells_.size() / 8) {
      for (const auto& [id, logged] : s.cells) apply_cell(id, logged);
    } else if (!s.cells.empty()) {
      for (std::size_t t = 0; t < cells_.size(); ++t) {
        if (t > 0 && cells_[t] == cells_[t - 1]) continue;
        const auto it = s.cells.find(cells_[t]);
        if (it != s.cells.end()) apply_cell(it->first, it->second);  // (again for a cell met again: the same)
      }
    }
  }

  // The moves of `pass` (run on this part) into the state, and what tiles from tile_end
  // on wait for.
  void record(PassState& s, const TiledRepair& pass, std::uint64_t tile_end) {
    const Dims& grid = field_.dims();
    for (const auto& [v, original] : pass.moved()) {
      const std::uint64_t key = edges_[v];
      const auto [it, fresh] = s.vertices.try_emplace(key);
      if (fresh) it->second.original = original;  // else an earlier step moved it first
      std::copy(mesh_.positions.data() + 3 * std::size_t(v), mesh_.positions.data() + 3 * std::size_t(v) + 3,
                it->second.position.begin());
      if (!mesh_.normals.empty())
        std::copy(mesh_.normals.data() + 3 * std::size_t(v), mesh_.normals.data() + 3 * std::size_t(v) + 3,
                  it->second.normal.begin());
      std::uint64_t around[4];
      int edge_in_cell[4];
      const int n = repair::cells_around(decode_edge(key, grid), grid, around, edge_in_cell);
      for (int k = 0; k < n; ++k) record_cell(s, around[k]);
    }
    s.pending = pass.pending_from(tile_end);
    std::sort(s.pending.begin(), s.pending.end());
    s.pending.erase(std::unique(s.pending.begin(), s.pending.end()), s.pending.end());
    const std::vector<std::uint64_t> visited = pass.visited();
    std::vector<std::uint64_t> merged;
    std::set_union(s.visited.begin(), s.visited.end(), visited.begin(), visited.end(), std::back_inserter(merged));
    s.visited.swap(merged);
    const ExtractStats::Repair stats = pass.stats();
    s.passes = std::max(s.passes, stats.passes);
    s.seconds += stats.seconds;
  }

 private:
  bool locate(std::uint64_t id, CellLayout& layout) {
    std::int64_t q[3];
    decode_cell(id, field_.dims(), q);
    return target().locate(q, layout);
  }

  void apply_cell(std::uint64_t id, const PassState::Cell& logged) {
    CellLayout layout;
    if (!locate(id, layout) || layout.triangle_count == 0) return;
    if (layout.triangle_count != logged.count)
      throw Error(ErrorCode::Internal, "repair chain: cell " + std::to_string(id) + " has another case on this rank");
    for (int t = 0; t < logged.count; ++t) {
      const std::uint64_t slot = target().slot(layout, t);
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = layout.vertex[logged.edges[std::size_t(3 * t + k)]];
        if (v == kNoVertex) throw Error(ErrorCode::Internal, "repair chain: a logged triangle corner is not here");
        mesh_.triangles[3 * slot + std::uint64_t(k)] = v;
      }
      if (!mesh_.face_groups.empty()) mesh_.face_groups[slot] = logged.groups[std::size_t(t)];
    }
  }

  void record_cell(PassState& s, std::uint64_t id) {
    CellLayout layout;
    if (!locate(id, layout) || layout.triangle_count == 0) return;
    PassState::Cell c;
    c.count = layout.triangle_count;
    for (int t = 0; t < c.count; ++t) {
      const std::uint64_t slot = target().slot(layout, t);
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = mesh_.triangles[3 * slot + std::uint64_t(k)];
        int e = 0;
        while (e < 12 && layout.vertex[std::size_t(e)] != v) ++e;
        if (e == 12) throw Error(ErrorCode::Internal, "repair chain: a triangle corner off its cell's edges");
        c.edges[std::size_t(3 * t + k)] = std::uint8_t(e);
      }
      c.groups[std::size_t(t)] = mesh_.face_groups.empty() ? 0 : mesh_.face_groups[slot];
    }
    s.cells[id] = c;
  }

  Mesh& mesh_;
  Buffer<std::uint64_t>& edges_;
  Buffer<std::uint64_t>& cells_;
  const SampleField& field_;
  const double iso_;
  std::unique_ptr<RepairMesh> target_;  // built when first needed
};

// Bricks of a finer grid (repair_step_brick) extracted again: a step's reach, or the
// bricks of the visited cells.
struct Extracted {
  Mesh mesh;
  Buffer<std::uint64_t> edges;
  RunRepairKeys keys;
};

// What a rank's part of the pass works with.
class RankSteps {
 public:
  RankSteps(const BrickPartition& partition, const VolumeSource& source, const ExtractOptions& options,
            const BrickOptions& bricks, const SampleField& field, RankRepairReport& report)
      : grid_(partition.grid()), fine_(grid_.dims(), repair_step_brick(grid_.brick())), source_(source),
        options_(options), plan_(plan_extraction(options)), field_(field), report_(report),
        active_(std::size_t(grid_.size()), 0), tiles_(repair_tile_counts(grid_.dims())) {
    for (std::uint32_t b : partition.order()) active_[b] = 1;
    fine_bricks_ = bricks;
    fine_bricks_.brick = fine_.brick();
  }

  std::unique_ptr<TiledRepair> pass() const {
    return std::make_unique<TiledRepair>(*plan_.cubes.table, plan_.cubes.isovalue, plan_.cubes.cut, field_,
                                         plan_.repair_params);
  }

  // Rank r's step of the chain: its tiles [begin, end) a step at a time, from `seeds`
  // (the kernels' bad cells in them) and the state of the ranks before.
  void run(PassState& s, const std::vector<std::uint64_t>& seeds, std::uint64_t begin, std::uint64_t end) {
    auto tile = [&](std::uint64_t id) {
      std::int64_t q[3];
      decode_cell(id, grid_.dims(), q);
      return repair_tile_of(grid_.dims(), q);
    };
    std::vector<std::pair<std::uint64_t, std::uint64_t>> seeded;  // (tile, cell), ascending
    for (std::uint64_t id : seeds) seeded.emplace_back(tile(id), id);
    std::sort(seeded.begin(), seeded.end());
    // The first tile from `from` on with a known bad or waiting cell (`end` if none).
    auto next_work = [&](std::uint64_t from) {
      const auto it = std::lower_bound(seeded.begin(), seeded.end(), std::make_pair(from, std::uint64_t(0)));
      std::uint64_t first = it != seeded.end() ? std::min(end, it->first) : end;
      for (std::uint64_t id : s.pending) {
        const std::uint64_t t = tile(id);
        if (t >= from && t < first) first = t;
      }
      return first;
    };
    for (std::uint64_t at = begin; at < end;) {
      const std::uint64_t first = next_work(at);
      if (first >= end) break;
      // kStepTiles from there, longer while more known work follows within kStepTiles
      // (cheaper than another step's margins), within the tile row.
      const std::uint64_t row_end = std::min(end, (first / std::uint64_t(tiles_[0]) + 1) * std::uint64_t(tiles_[0]));
      std::uint64_t last = std::min(row_end, first + kStepTiles);
      for (std::uint64_t t = next_work(last); t < row_end && t < last + kStepTiles; t = next_work(last))
        last = std::min(row_end, t + kStepTiles);
      std::vector<std::uint64_t> cells(s.pending);
      for (auto it = std::lower_bound(seeded.begin(), seeded.end(), std::make_pair(first, std::uint64_t(0)));
           it != seeded.end() && it->first < last; ++it)
        cells.push_back(it->second);
      Extracted part;
      extract(reach(first, last), part);
      Region region(part.mesh, part.edges, part.keys.triangle_cells, field_, plan_.cubes.isovalue);
      region.apply(s);
      const std::unique_ptr<TiledRepair> step = pass();
      step->add_bad_cells(cells);
      step->run_tiles(region.target(), first, last);
      region.record(s, *step, last);
      report_.steps += 1;
      at = last;
    }
  }

  // Fold-overs left in the rank's own bricks' visited cells, with the final state: a
  // cell's count needs only its own triangles, so their bricks are extracted a batch at
  // a time (kFoldBatch of them), which bounds the mesh held where the pass visited
  // everywhere.
  std::size_t own_foldovers(const PassState& done, const std::vector<std::uint8_t>& own) {
    std::vector<std::pair<std::uint32_t, std::uint64_t>> cells;  // (fine brick, cell)
    for (std::uint64_t id : done.visited) {
      std::int64_t q[3];
      decode_cell(id, grid_.dims(), q);
      if (own[std::size_t(brick_of(grid_, q))]) cells.emplace_back(std::uint32_t(brick_of(fine_, q)), id);
    }
    std::sort(cells.begin(), cells.end());
    const std::unique_ptr<TiledRepair> counter = pass();
    std::size_t folds = 0;
    for (std::size_t at = 0; at < cells.size();) {
      std::vector<std::uint32_t> bricks;
      std::vector<std::uint64_t> batch;
      for (; at < cells.size() && (bricks.size() < kFoldBatch || bricks.back() == cells[at].first); ++at) {
        if (bricks.empty() || bricks.back() != cells[at].first) bricks.push_back(cells[at].first);
        batch.push_back(cells[at].second);
      }
      std::sort(batch.begin(), batch.end());
      Extracted part;
      extract(bricks, part);
      Region region(part.mesh, part.edges, part.keys.triangle_cells, field_, plan_.cubes.isovalue);
      region.apply(done);
      folds += counter->foldovers(region.target(), batch);
    }
    return folds;
  }

 private:
  static std::int64_t brick_of(const BrickGrid& grid, const std::int64_t q[3]) {
    Dims c;
    for (int a = 0; a < 3; ++a) c[a] = std::min(q[a] / grid.brick(), grid.counts()[a] - 1);
    return grid.index(c);
  }

  // The active fine bricks holding a cell within kRepairMargin of tiles [first, last) of
  // one tile row, ascending.
  std::vector<std::uint32_t> reach(std::uint64_t first, std::uint64_t last) const {
    const std::int64_t n0 = tiles_[0], n1 = tiles_[1];
    const std::int64_t x0 = std::int64_t(first) % n0, x1 = std::int64_t(last - 1) % n0;
    const std::int64_t y = std::int64_t(first) / n0 % n1, z = std::int64_t(first) / (n0 * n1);
    const std::int64_t lo[3] = {x0 * kRepairTile, y * kRepairTile, z * kRepairTile};
    const std::int64_t hi[3] = {(x1 + 1) * kRepairTile, (y + 1) * kRepairTile, (z + 1) * kRepairTile};
    std::int64_t from[3], to[3];  // fine brick coordinates, inclusive
    for (int a = 0; a < 3; ++a) {
      from[a] = std::max<std::int64_t>(0, lo[a] - kRepairMargin) / fine_.brick();
      to[a] = std::min(fine_.counts()[a] - 1, (hi[a] - 1 + kRepairMargin) / fine_.brick());
    }
    std::vector<std::uint32_t> out;
    for (std::int64_t k = from[2]; k <= to[2]; ++k)
      for (std::int64_t j = from[1]; j <= to[1]; ++j)
        for (std::int64_t i = from[0]; i <= to[0]; ++i) {
          const std::int64_t f = fine_.index({i, j, k});
          const std::int64_t corner[3] = {i * fine_.brick(), j * fine_.brick(), k * fine_.brick()};
          if (active_[std::size_t(brick_of(grid_, corner))]) out.push_back(std::uint32_t(f));
        }
    return out;  // ascending: z, then y, then x
  }

  void extract(const std::vector<std::uint32_t>& bricks, Extracted& out) {
    if (bricks.empty()) return;
    BrickStats stats;
    const std::unique_ptr<MeshSink> sink = mesh_memory_sink(out.mesh);
    extract_brick_run(source_, options_, fine_bricks_, BrickRun{&bricks, &out.edges, nullptr, &out.keys}, *sink, &stats);
    report_.halo_bricks += double(bricks.size());
    report_.halo_bytes_read += double(stats.bytes_read);
    report_.halo_file_bytes_read += double(stats.file_bytes_read);
    const Mesh& m = out.mesh;
    report_.step_held_bytes = std::max(report_.step_held_bytes,
                                       double(4 * (m.positions.size() + m.normals.size() + m.triangles.size()) +
                                              m.face_groups.size() + 8 * (out.edges.size() + out.keys.triangle_cells.size())));
  }

  const BrickGrid& grid_;
  const BrickGrid fine_;
  const VolumeSource& source_;
  const ExtractOptions& options_;
  BrickOptions fine_bricks_;  // the job's, with the finer grid's brick
  const ExtractionPlan plan_;
  const SampleField& field_;
  RankRepairReport& report_;
  std::vector<std::uint8_t> active_;  // per brick of the job's grid
  const Dims tiles_;
};

// The kernels' bad cells each rank's tiles start from: this rank's own, and those other
// ranks' bricks have in its tiles (sent to it; ranks with none to send send nothing but
// a count).
std::vector<std::uint64_t> exchange_bad_cells(MPI_Comm comm, const BrickGrid& grid,
                                              const std::vector<std::uint64_t>& runs,
                                              const std::vector<std::uint64_t>& bad_cells, RankRepairReport& report) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<std::vector<std::uint64_t>> to(static_cast<std::size_t>(size));
  for (std::uint64_t id : bad_cells) {
    std::int64_t q[3];
    decode_cell(id, grid.dims(), q);
    const std::uint64_t t = repair_tile_of(grid.dims(), q);
    const auto r = std::upper_bound(runs.begin(), runs.end(), t) - runs.begin() - 1;  // runs[r] <= t < runs[r + 1]
    to[std::size_t(std::clamp<std::ptrdiff_t>(r, 0, size - 1))].push_back(id);
  }
  const std::size_t ranks = std::size_t(size);
  std::vector<int> send_counts(ranks, 0), send_at(ranks, 0), receive_counts(ranks, 0), receive_at(ranks, 0);
  std::vector<std::uint64_t> sent;
  for (int r = 0; r < size; ++r) {
    send_at[std::size_t(r)] = int(sent.size());
    send_counts[std::size_t(r)] = int(to[std::size_t(r)].size());
    sent.insert(sent.end(), to[std::size_t(r)].begin(), to[std::size_t(r)].end());
  }
  if (sent.size() > std::size_t(std::numeric_limits<int>::max())) abort_job(comm, "repair: over 2^31 bad cells on a rank");
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, comm);
  std::size_t total = 0;
  for (int r = 0; r < size; ++r) {
    receive_at[std::size_t(r)] = int(total);
    total += std::size_t(receive_counts[std::size_t(r)]);
  }
  if (total > std::size_t(std::numeric_limits<int>::max())) abort_job(comm, "repair: over 2^31 bad cells for a rank");
  std::vector<std::uint64_t> received(total);
  MPI_Alltoallv(sent.data(), send_counts.data(), send_at.data(), MPI_UINT64_T, received.data(), receive_counts.data(),
                receive_at.data(), MPI_UINT64_T, comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);  // (what a rank keeps for itself is not traffic)
  report.bytes_sent += 8.0 * double(sent.size() - to[std::size_t(rank)].size());
  report.bytes_received += 8.0 * double(total - std::size_t(receive_counts[std::size_t(rank)]));
  return received;
}

}  // namespace

std::vector<std::uint64_t> repair_tile_runs(const BrickPartition& partition) {
  const int ranks = partition.ranks();
  const Dims& dims = partition.grid().dims();
  const Dims n = repair_tile_counts(dims);
  std::vector<std::uint64_t> first(std::size_t(ranks) + 1, 0);
  first[std::size_t(ranks)] = std::uint64_t(n[0] * n[1] * n[2]);
  for (int r = ranks - 1; r >= 1; --r) {
    const std::vector<std::uint32_t> bricks = partition.bricks_of(r);
    first[std::size_t(r)] =
        bricks.empty() ? first[std::size_t(r) + 1] : repair_tile_of(dims, partition.grid().box(bricks.front()).lo.data());
  }
  return first;
}

std::int64_t repair_step_brick(std::int64_t brick) {
  for (std::int64_t h = 8; h <= kRepairTile && h < brick; ++h)
    if (brick % h == 0) return h;
  return brick;
}

std::int64_t repair_halo_brick(std::int64_t brick) {
  if (brick <= kRepairTile) return brick;
  for (std::int64_t h = kRepairTile; h >= 8; --h)
    if (brick % h == 0) return h;
  return brick;
}

RepairHalo repair_halo(const BrickPartition& partition, const std::vector<std::uint64_t>& runs, int rank) {
  const BrickGrid& grid = partition.grid();
  RepairHalo out;
  out.brick = repair_halo_brick(grid.brick());
  const std::uint64_t begin = runs[std::size_t(rank)], end = runs[std::size_t(rank) + 1];
  if (begin == end) return out;
  const BrickGrid fine(grid.dims(), out.brick);
  const std::int64_t per = grid.brick() / out.brick;  // fine bricks per brick along an axis
  const Dims n = repair_tile_counts(grid.dims());
  std::vector<std::uint8_t> mine(std::size_t(grid.size()), 0);
  for (std::uint32_t b : partition.bricks_of(rank)) mine[b] = 1;
  auto number = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return std::uint64_t(x + n[0] * (y + n[1] * z)); };
  // Whether a tile of the run reaches (kRepairMargin cells) the cells [lo, hi) of a box.
  auto reached = [&](const BrickBox& box) {
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, box.lo[a] - kRepairMargin) / kRepairTile;
      hi[a] = std::min(n[a] - 1, (box.hi[a] - 1 + kRepairMargin) / kRepairTile);
    }
    if (number(hi[0], hi[1], hi[2]) < begin || number(lo[0], lo[1], lo[2]) >= end) return false;
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)  // a row of tiles: a contiguous range of numbers
        if (number(lo[0], y, z) < end && number(hi[0], y, z) >= begin) return true;
    return false;
  };
  for (std::uint32_t b : partition.order()) {
    if (mine[b] || !reached(grid.box(b))) continue;
    const Dims c = grid.coords(b);
    for (std::int64_t z = c[2] * per; z < std::min((c[2] + 1) * per, fine.counts()[2]); ++z)
      for (std::int64_t y = c[1] * per; y < std::min((c[1] + 1) * per, fine.counts()[1]); ++y)
        for (std::int64_t x = c[0] * per; x < std::min((c[0] + 1) * per, fine.counts()[0]); ++x) {
          const std::int64_t f = fine.index({x, y, z});
          if (reached(fine.box(f))) out.bricks.push_back(std::uint32_t(f));
        }
  }
  std::sort(out.bricks.begin(), out.bricks.end());
  return out;
}

RankRepairReport repair_chain(MPI_Comm comm, const BrickPartition& partition, const VolumeSource& source,
                              const ExtractOptions& options, const BrickOptions& bricks,
                              const std::vector<std::uint64_t>& bad_cells) {
  const auto start = std::chrono::steady_clock::now();
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  RankRepairReport report;
  const std::vector<std::uint64_t> runs = repair_tile_runs(partition);
  const ExtractionPlan plan = plan_extraction(options);
  std::unique_ptr<SampleField> field;
  std::unique_ptr<RankSteps> steps;
  tbb::task_arena arena(plan.threads);
  std::vector<std::uint64_t> seeds;
  agree(comm, [&] {
    field = source_sample_field(source, repair_field_bytes(bricks.memory_limit));
    steps = std::make_unique<RankSteps>(partition, source, options, bricks, *field, report);
  });
  seeds = exchange_bad_cells(comm, partition.grid(), runs, bad_cells, report);

  // The chain: forward through the ranks' tile runs, then the whole pass's changes back.
  PassState done;
  agree(comm, [&] {
    std::exception_ptr failure;
    PassState s;
    if (rank > 0) s = receive_state(comm, rank - 1, kForwardTag, report);
    try {
      if (!s.failed)
        arena.execute([&] { steps->run(s, seeds, runs[std::size_t(rank)], runs[std::size_t(rank) + 1]); });
    } catch (...) {
      failure = std::current_exception();
      s = PassState{};
      s.failed = true;
    }
    if (rank + 1 < size) {
      send_state(comm, rank + 1, kForwardTag, s, report);
      done = receive_state(comm, rank + 1, kBackTag, report);
    } else {
      done = s;
    }
    if (failure) {
      done = PassState{};
      done.failed = true;
    }
    if (rank > 0) send_state(comm, rank - 1, kBackTag, done, report);
    if (failure) std::rethrow_exception(failure);
    if (done.failed) return;  // the failing rank's error is the one agreed on
    std::vector<std::uint8_t> own(std::size_t(partition.grid().size()), 0);
    for (std::uint32_t b : partition.bricks_of(rank)) own[b] = 1;
    arena.execute([&] { report.stats.foldovers = steps->own_foldovers(done, own); });
  });
  std::uint64_t folds = report.stats.foldovers, all_folds = 0;
  MPI_Allreduce(&folds, &all_folds, 1, MPI_UINT64_T, MPI_SUM, comm);
  report.stats.foldovers = std::size_t(all_folds);
  for (const auto& entry : done.vertices) report.stats.vertices_changed += entry.second.original != entry.second.position;
  report.stats.passes = done.passes;
  report.stats.seconds = done.seconds;
  report.changes = std::move(done);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

RankRepairReport repair_across_ranks(MPI_Comm comm, const BrickPartition& partition, const VolumeSource& source,
                                     const ExtractOptions& options, const BrickOptions& bricks, RankMesh own) {
  RankRepairReport report = repair_chain(comm, partition, source, options, bricks, own.keys.bad_cells);
  agree(comm, [&] {
    if (report.changes.vertices.empty() && report.changes.cells.empty()) return;
    const std::unique_ptr<SampleField> field = source_sample_field(source, repair_field_bytes(bricks.memory_limit));
    tbb::task_arena arena(plan_extraction(options).threads);
    arena.execute([&] {
      Region(own.mesh, own.vertex_edges, own.keys.triangle_cells, *field, plan_extraction(options).cubes.isovalue)
          .apply(report.changes);
    });
  });
  return report;
}

SpoolPatch spool_patch(const PassState& changes, const Dims& grid, const Orientation& orientation) {
  SpoolPatch out;
  for (const auto& [key, v] : changes.vertices) {
    SpoolPatch::Vertex& p = out.vertices[key] = {v.position, v.normal};
    if (orientation.identity()) continue;  // passed on as they are (oriented_sink)
    orientation.positions(v.position.data(), 1, p.position.data());
    orientation.normals(v.normal.data(), 1, p.normal.data());
  }
  for (const auto& [id, cell] : changes.cells) {
    std::int64_t q[3];
    decode_cell(id, grid, q);
    std::vector<SpoolPatch::Triangle>& triangles = out.cells[id];
    for (int t = 0; t < cell.count; ++t) {
      SpoolPatch::Triangle& tri = triangles.emplace_back();
      for (int k = 0; k < 3; ++k) {
        const int e = cell.edges[std::size_t(3 * t + k)];
        const auto& o = cube::kEdgeOrigin[std::size_t(e)];
        tri.corners[std::size_t(k)] = edge_key(grid, q[0] + o[0], q[1] + o[1], q[2] + o[2], cube::kEdgeAxis[std::size_t(e)]);
      }
      if (orientation.flips_winding()) std::swap(tri.corners[1], tri.corners[2]);
      tri.group = cell.groups[std::size_t(t)];
    }
  }
  return out;
}

}  // namespace eg::mpi
