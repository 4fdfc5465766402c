#include "mpi/rank_fragments.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <limits>

#include "engine/grid_keys.h"

namespace eg::mpi {

FragmentSpool::FragmentSpool(const std::string& path, const std::string& output, const BrickGrid& grid,
                             const io::PrecomputedGrid& target, const std::vector<std::uint32_t>& run, RankWeld& weld,
                             Buffer<std::uint64_t>& vertex_edges, const std::vector<BrickTriangles>& brick_triangles,
                             int threads, Buffer<std::uint64_t>* triangle_cells)
    : grid_(grid), target_(target), weld_(weld), edges_(vertex_edges), bricks_(brick_triangles), output_(output),
      file_(path, "cannot write " + output), cells_(triangle_cells),
      records_(triangle_cells ? std::make_unique<SpoolFile>(path + ".records", "cannot write " + output) : nullptr),
      threads_(std::max(1, threads)), tally_("cannot write " + output),
      batch_most_(threads > 1 ? 2 * std::size_t(threads) : 1) {
  place_.reserve(run.size());
  for (std::size_t i = 0; i < run.size(); ++i) place_.emplace(std::int64_t(run[i]), i);
}

std::uint32_t FragmentSpool::later_sharers(std::uint64_t edge, std::size_t place) const {
  std::int64_t bricks[4];
  const int n = grid_.edge_bricks(decode_edge(edge, grid_.dims()), bricks);
  std::uint32_t later = 0;
  for (int i = 0; i < n; ++i) {
    const auto it = place_.find(bricks[i]);
    if (it != place_.end() && it->second > place) ++later;
  }
  return later;
}

std::size_t FragmentSpool::kept_bytes() const {
  return kept_.size() * (sizeof(Kept) + sizeof(std::uint32_t) + 2 * sizeof(void*));  // with the map's node
}

void FragmentSpool::append(const MeshPiece& piece) {
  tally_.check(piece);
  const std::string context = "cannot write " + output_;
  if (piece.values) throw Error(ErrorCode::Internal, context + ": a distributed extraction samples no values");
  if (bricks_.size() != pieces_ + 1 || edges_.size() < piece.vertex_count || bricks_.back().triangles != piece.triangle_count ||
      (cells_ && cells_->size() < piece.triangle_count))
    throw Error(ErrorCode::Internal, context + ": a piece came without its brick or its vertices' grid edges");
  const BrickTriangles brick = bricks_.back();
  const auto at = place_.find(brick.brick);
  if (at == place_.end()) throw Error(ErrorCode::Internal, context + ": a piece of a brick outside the rank's run");
  const std::size_t place = at->second;
  const std::uint64_t* edges = edges_.data() + (edges_.size() - piece.vertex_count);
  ++pieces_;

  // The fragment's own mesh: the vertices its triangles use (this piece's, or kept from
  // an earlier brick) in order of first use, as encode_fragment numbers them in the
  // rank's whole mesh, so the bytes are the same.
  local_.clear();
  used_old_.clear();
  Pending p;
  p.coords = grid_.coords(brick.brick);
  p.triangles.resize(3 * piece.triangle_count);
  for (std::size_t i = 0; i < 3 * piece.triangle_count; ++i) {
    const std::uint32_t id = piece.triangles[i];
    const auto [it, added] = local_.emplace(id, std::uint32_t(local_.size()));
    p.triangles[i] = it->second;
    if (!added) continue;
    if (id >= piece.first_vertex) {
      const std::size_t v = std::size_t(id - piece.first_vertex);
      p.positions.insert(p.positions.end(), piece.positions + 3 * v, piece.positions + 3 * v + 3);
      p.edges.push_back(edges[v]);
      continue;
    }
    const auto k = kept_.find(id);
    if (k == kept_.end())
      throw Error(ErrorCode::Internal, context + ": a brick uses an earlier brick's vertex that no later brick shares");
    p.positions.insert(p.positions.end(), k->second.position, k->second.position + 3);
    p.edges.push_back(k->second.edge);
    used_old_.push_back(id);
  }
  triangles_ += piece.triangle_count;

  // A kept vertex is dropped once every later brick sharing its edge has used it; this
  // piece's vertices are kept for the later bricks that share their edges.
  for (const std::uint32_t id : used_old_) {
    const auto k = kept_.find(id);
    if (--k->second.left == 0) kept_.erase(k);
  }
  for (std::size_t v = 0; v < piece.vertex_count; ++v) {
    weld_.add(edges[v]);
    const std::uint32_t later = later_sharers(edges[v], place);
    if (later == 0) continue;
    Kept k{{piece.positions[3 * v], piece.positions[3 * v + 1], piece.positions[3 * v + 2]}, edges[v], later};
    kept_.emplace(std::uint32_t(piece.first_vertex + v), k);
  }
  edges_.clear();
  kept_bytes_ = std::max(kept_bytes_, kept_bytes());
  if (cells_) {  // the repair pass: recorded, to be patched and encoded after it
    p.cells.assign(cells_->end() - std::ptrdiff_t(piece.triangle_count), cells_->end());
    cells_->clear();
    held_bytes_ = std::max(held_bytes_, piece.vertex_count * (3 * sizeof(float) + 8) +
                                            piece.triangle_count * (3 * sizeof(std::uint32_t) + 8) + kept_bytes() +
                                            p.mesh_bytes());
    if (piece.triangle_count > 0) write_record(p);
    return;
  }

  if (piece.triangle_count > 0) {
    batch_bytes_ += p.mesh_bytes();
    batch_.push_back(std::move(p));
  }
  held_bytes_ = std::max(held_bytes_, piece.vertex_count * (3 * sizeof(float) + 8) +
                                          piece.triangle_count * 3 * sizeof(std::uint32_t) + kept_bytes() + batch_bytes_);
  if (batch_.size() >= batch_most_) encode_batch();
}

// A record: coords (3 int64), vertex and triangle counts (2 uint64), positions, edges,
// triangles, cells (native byte order: the rank reads its own).
void FragmentSpool::write_record(const Pending& p) {
  const std::int64_t coords[3] = {p.coords[0], p.coords[1], p.coords[2]};
  const std::uint64_t counts[2] = {p.edges.size(), p.cells.size()};
  records_->append(reinterpret_cast<const char*>(coords), sizeof coords);
  records_->append(reinterpret_cast<const char*>(counts), sizeof counts);
  records_->append(reinterpret_cast<const char*>(p.positions.data()), 4 * p.positions.size());
  records_->append(reinterpret_cast<const char*>(p.edges.data()), 8 * p.edges.size());
  records_->append(reinterpret_cast<const char*>(p.triangles.data()), 4 * p.triangles.size());
  records_->append(reinterpret_cast<const char*>(p.cells.data()), 8 * p.cells.size());
  record_ends_.push_back(records_->size());
}

FragmentSpool::Pending FragmentSpool::read_record(std::size_t i) const {
  std::uint64_t at = i == 0 ? 0 : record_ends_[i - 1];
  auto read = [&](void* out, std::size_t bytes) {
    records_->read(at, static_cast<char*>(out), bytes);
    at += bytes;
  };
  std::int64_t coords[3];
  std::uint64_t counts[2];
  read(coords, sizeof coords);
  read(counts, sizeof counts);
  Pending p;
  p.coords = {coords[0], coords[1], coords[2]};
  p.positions.resize(3 * counts[0]);
  p.edges.resize(counts[0]);
  p.triangles.resize(3 * counts[1]);
  p.cells.resize(counts[1]);
  read(p.positions.data(), 4 * p.positions.size());
  read(p.edges.data(), 8 * p.edges.size());
  read(p.triangles.data(), 4 * p.triangles.size());
  read(p.cells.data(), 8 * p.cells.size());
  if (at != record_ends_[i]) throw Error(ErrorCode::Internal, "cannot write " + output_ + ": a fragment record does not parse");
  return p;
}

void FragmentSpool::encode_repaired(const SpoolPatch& patch) {
  const std::string context = "cannot write " + output_;
  if (!records_) throw Error(ErrorCode::Internal, context + ": no fragment records to repair");
  tbb::task_arena arena(threads_);
  std::unordered_map<std::uint64_t, std::uint32_t> vertex_of;  // grid edge -> the fragment's vertex
  std::unordered_map<std::uint64_t, std::size_t> seen;         // a patched cell's triangles so far
  for (std::size_t i = 0; i < record_ends_.size(); ++i) {
    Pending p = read_record(i);
    if (!patch.empty()) {
      vertex_of.clear();
      for (std::size_t v = 0; v < p.edges.size(); ++v) {
        vertex_of.emplace(p.edges[v], std::uint32_t(v));
        const auto moved = patch.vertices.find(p.edges[v]);
        if (moved != patch.vertices.end()) std::copy_n(moved->second.position.data(), 3, p.positions.data() + 3 * v);
      }
      // A patched cell's k-th triangle here is its k-th in the patch (a cell lies in one
      // brick: all of its triangles are in this fragment).
      seen.clear();
      for (std::size_t t = 0; t < p.cells.size(); ++t) {
        const auto cell = patch.cells.find(p.cells[t]);
        if (cell == patch.cells.end()) continue;
        const std::size_t k = seen[p.cells[t]]++;
        if (k >= cell->second.size())
          throw Error(ErrorCode::Internal, context + ": a repaired cell has more triangles here than the pass gave it");
        for (int c = 0; c < 3; ++c) {
          const auto v = vertex_of.find(cell->second[k].corners[std::size_t(c)]);
          if (v == vertex_of.end())
            throw Error(ErrorCode::Internal, context + ": a repaired triangle uses a vertex its brick does not have");
          p.triangles[3 * t + std::size_t(c)] = v->second;
        }
      }
      for (const auto& [cell, count] : seen)
        if (count != patch.cells.at(cell).size())
          throw Error(ErrorCode::Internal, context + ": a repaired cell has fewer triangles here than the pass gave it");
    }
    p.cells = {};
    batch_bytes_ += p.mesh_bytes();
    batch_.push_back(std::move(p));
    if (batch_.size() >= batch_most_) arena.execute([&] { encode_batch(); });
  }
  arena.execute([&] { encode_batch(); });
  file_.flush();
}

void FragmentSpool::encode_batch() {
  // In the pipeline's arena (this runs in its serial stitch stage): the other threads
  // take a share between their bricks.
  tbb::parallel_for(std::size_t(0), batch_.size(), [&](std::size_t i) {
    Pending& p = batch_[i];
    p.bytes = io::encode_fragment(target_, p.coords, p.positions.data(), p.edges.data(), p.triangles.data(),
                                  p.triangles.size() / 3, output_);
  });
  std::size_t encoded = 0;
  for (const Pending& p : batch_) {
    if (p.bytes.size() > std::numeric_limits<std::uint32_t>::max())
      throw Error(ErrorCode::Unsupported, "a mesh fragment over 4 GiB");
    encoded += p.bytes.size();
    largest_fragment_ = std::max(largest_fragment_, p.bytes.size());
  }
  held_bytes_ = std::max(held_bytes_, kept_bytes() + batch_bytes_ + encoded);
  for (const Pending& p : batch_) {
    file_.append(p.bytes.data(), p.bytes.size());
    entries_.push_back({p.coords, std::uint32_t(p.bytes.size())});
  }
  batch_.clear();
  batch_bytes_ = 0;
}

void FragmentSpool::finish() {
  tally_.finish();
  if (records_) {  // encoded after the repair pass (encode_repaired)
    records_->flush();
    return;
  }
  encode_batch();
  file_.flush();
}

}  // namespace eg::mpi
