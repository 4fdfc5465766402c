#include "mpi/rank_weld.h"

#include <algorithm>
#include <string>

#include "engine/grid_keys.h"

namespace eg::mpi {
namespace {

constexpr int kSeamTag = 17001;

}  // namespace

RankWeld::RankWeld(const BrickPartition& partition, int rank)
    : partition_(partition), rank_(rank), neighbours_(partition.neighbours(rank)), send_(neighbours_.size()) {
  traffic_.neighbours = int(neighbours_.size());
}

RankWeld::RankWeld(const BrickPartition& partition, int rank, const Buffer<std::uint64_t>& vertex_edges)
    : RankWeld(partition, rank) {
  for (std::uint64_t edge : vertex_edges) add(edge);
}

bool RankWeld::add(std::uint64_t edge) {
  const std::uint64_t v = count_++;
  const BrickGrid& grid = partition_.grid();
  std::int64_t bricks[4];
  const int n = grid.edge_bricks(decode_edge(edge, grid.dims()), bricks);
  if (n == 1) return true;  // inside a brick: no other rank can have it
  std::int64_t first = -1;
  int ranks[4];
  for (int i = 0; i < n; ++i) {
    const std::int64_t p = partition_.position(bricks[i]);
    ranks[i] = p < 0 ? -1 : partition_.rank_at(p);
    if (p >= 0 && (first < 0 || p < first)) first = p;
  }
  const int owner = partition_.rank_at(first);  // a brick of this rank holds it, so first >= 0
  if (owner != rank_) {
    foreign_.push_back({edge, v});
    return false;
  }
  for (int i = 0; i < n; ++i) {
    if (ranks[i] < 0 || ranks[i] == rank_) continue;
    const auto it = std::lower_bound(neighbours_.begin(), neighbours_.end(), ranks[i]);
    std::vector<Shared>& list = send_[std::size_t(it - neighbours_.begin())];
    if (list.empty() || list.back().local != v) list.push_back({edge, v});
  }
  return true;
}

std::size_t RankWeld::foreign_at(std::uint64_t local) const {
  const auto it = std::lower_bound(foreign_.begin(), foreign_.end(), local,
                                   [](const Shared& s, std::uint64_t v) { return s.local < v; });
  return it != foreign_.end() && it->local == local ? std::size_t(it - foreign_.begin()) : foreign_.size();
}

std::uint64_t RankWeld::own_index(std::size_t local) const {
  const auto before = std::lower_bound(foreign_.begin(), foreign_.end(), std::uint64_t(local),
                                       [](const Shared& s, std::uint64_t v) { return s.local < v; });
  return local - std::uint64_t(before - foreign_.begin());
}

std::uint64_t RankWeld::own_id(std::uint64_t local) const { return first_ + own_index(std::size_t(local)); }

std::uint64_t RankWeld::global_id(std::size_t local) const {
  const std::size_t f = foreign_at(local);
  return f < foreign_.size() ? foreign_id_[f] : own_id(local);
}

std::size_t RankWeld::held_bytes() const {
  std::size_t bytes = foreign_.capacity() * sizeof(Shared) + foreign_id_.capacity() * sizeof(std::uint64_t);
  for (const std::vector<Shared>& list : send_) bytes += list.capacity() * sizeof(Shared);
  return bytes;
}

void RankWeld::exchange(MPI_Comm comm, std::uint64_t first_vertex) {
  first_ = first_vertex;

  // Later neighbours get (edge, id) pairs of the vertices this rank owns, sorted by edge.
  std::vector<std::vector<std::uint64_t>> out(neighbours_.size());
  std::vector<MPI_Request> requests;
  for (std::size_t i = 0; i < neighbours_.size(); ++i) {
    if (neighbours_[i] < rank_) continue;
    std::vector<Shared>& list = send_[i];
    std::sort(list.begin(), list.end(), [](const Shared& a, const Shared& b) { return a.key < b.key; });
    out[i].reserve(2 * list.size());
    for (const Shared& s : list) out[i].insert(out[i].end(), {s.key, own_id(s.local)});
    requests.emplace_back();
    MPI_Isend(out[i].data(), int(out[i].size()), MPI_UINT64_T, neighbours_[i], kSeamTag, comm, &requests.back());
    traffic_.pairs_sent += list.size();
    traffic_.bytes_sent += 8 * out[i].size();
  }
  // Earlier neighbours send theirs; this rank's foreign vertices are found among them.
  std::vector<std::uint64_t> pairs;  // all received, merged: (edge, id), sorted by edge
  for (int q : neighbours_) {
    if (q > rank_) continue;
    MPI_Status status;
    MPI_Probe(q, kSeamTag, comm, &status);
    int count = 0;
    MPI_Get_count(&status, MPI_UINT64_T, &count);
    const std::size_t at = pairs.size();
    pairs.resize(at + std::size_t(count));
    MPI_Recv(pairs.data() + at, count, MPI_UINT64_T, q, kSeamTag, comm, MPI_STATUS_IGNORE);
    traffic_.pairs_received += std::uint64_t(count) / 2;
    traffic_.bytes_received += 8 * std::uint64_t(count);
  }
  MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE);

  std::vector<std::pair<std::uint64_t, std::uint64_t>> ids(pairs.size() / 2);
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = {pairs[2 * i], pairs[2 * i + 1]};
  std::sort(ids.begin(), ids.end());
  std::size_t missing = 0;
  foreign_id_.assign(foreign_.size(), 0);
  for (std::size_t i = 0; i < foreign_.size(); ++i) {
    const auto it = std::lower_bound(ids.begin(), ids.end(), std::make_pair(foreign_[i].key, std::uint64_t(0)));
    if (it == ids.end() || it->first != foreign_[i].key) {
      ++missing;
      continue;
    }
    foreign_id_[i] = it->second;
  }
  if (missing > 0)
    throw Error(ErrorCode::Unsupported,
                std::to_string(missing) + " vertices on rank " + std::to_string(rank_) +
                    "'s seams have no owner on an earlier rank (NaN samples next to a rank seam are not supported)");
}

}  // namespace eg::mpi
