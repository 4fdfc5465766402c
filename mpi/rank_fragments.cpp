#include "mpi/rank_fragments.h"

#include <algorithm>
#include <limits>

#include "engine/grid_keys.h"

namespace eg::mpi {

FragmentSpool::FragmentSpool(const std::string& path, const std::string& output, const BrickGrid& grid,
                             const io::PrecomputedGrid& target, const std::vector<std::uint32_t>& run, RankWeld& weld,
                             Buffer<std::uint64_t>& vertex_edges, const std::vector<BrickTriangles>& brick_triangles)
    : grid_(grid), target_(target), weld_(weld), edges_(vertex_edges), bricks_(brick_triangles), output_(output),
      file_(path, "cannot write " + output), tally_("cannot write " + output) {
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

void FragmentSpool::append(const MeshPiece& piece) {
  tally_.check(piece);
  const std::string context = "cannot write " + output_;
  if (piece.values) throw Error(ErrorCode::Internal, context + ": a distributed extraction samples no values");
  if (bricks_.size() != pieces_ + 1 || edges_.size() < piece.vertex_count || bricks_.back().triangles != piece.triangle_count)
    throw Error(ErrorCode::Internal, context + ": a piece came without its brick or its vertices' grid edges");
  const BrickTriangles brick = bricks_.back();
  const auto at = place_.find(brick.brick);
  if (at == place_.end()) throw Error(ErrorCode::Internal, context + ": a piece of a brick outside the rank's run");
  const std::size_t place = at->second;
  const std::uint64_t* edges = edges_.data() + (edges_.size() - piece.vertex_count);
  ++pieces_;

  // The fragment's own mesh: the vertices its triangles use (this piece's, or kept from
  // an earlier brick), which encode_fragment numbers by first use as it would in the
  // rank's whole mesh, so the bytes are the same.
  local_.clear();
  positions_.clear();
  fragment_edges_.clear();
  used_old_.clear();
  triangles_out_.resize(3 * piece.triangle_count);
  for (std::size_t i = 0; i < 3 * piece.triangle_count; ++i) {
    const std::uint32_t id = piece.triangles[i];
    const auto [it, added] = local_.emplace(id, std::uint32_t(local_.size()));
    triangles_out_[i] = it->second;
    if (!added) continue;
    if (id >= piece.first_vertex) {
      const std::size_t v = std::size_t(id - piece.first_vertex);
      positions_.insert(positions_.end(), piece.positions + 3 * v, piece.positions + 3 * v + 3);
      fragment_edges_.push_back(edges[v]);
      continue;
    }
    const auto k = kept_.find(id);
    if (k == kept_.end())
      throw Error(ErrorCode::Internal, context + ": a brick uses an earlier brick's vertex that no later brick shares");
    positions_.insert(positions_.end(), k->second.position, k->second.position + 3);
    fragment_edges_.push_back(k->second.edge);
    used_old_.push_back(id);
  }
  std::string bytes;
  if (piece.triangle_count > 0) {
    bytes = io::encode_fragment(target_, grid_.coords(brick.brick), positions_.data(), fragment_edges_.data(),
                                triangles_out_.data(), piece.triangle_count, output_);
    if (bytes.size() > std::numeric_limits<std::uint32_t>::max())
      throw Error(ErrorCode::Unsupported, "a mesh fragment over 4 GiB");
    file_.append(bytes.data(), bytes.size());
    entries_.push_back({grid_.coords(brick.brick), std::uint32_t(bytes.size())});
    largest_fragment_ = std::max(largest_fragment_, bytes.size());
  }
  triangles_ += piece.triangle_count;

  // What is held now: the piece, the kept vertices, the fragment's mesh and bytes.
  const std::size_t kept_bytes = kept_.size() * (sizeof(Kept) + sizeof(std::uint32_t) + 2 * sizeof(void*));
  kept_bytes_ = std::max(kept_bytes_, kept_bytes);
  held_bytes_ = std::max(held_bytes_, piece.vertex_count * (3 * sizeof(float) + 8) +
                                          piece.triangle_count * 3 * sizeof(std::uint32_t) + kept_bytes +
                                          local_.size() * (3 * sizeof(float) + 8 + 16) + triangles_out_.size() * 4 +
                                          bytes.size());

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
}

void FragmentSpool::finish() {
  tally_.finish();
  file_.flush();
}

}  // namespace eg::mpi
