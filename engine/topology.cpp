#include "engine/topology.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>

#include "engine/bucket_reduce.h"

namespace eg {
namespace {

// ---- a whole mesh: edges grouped by their lower vertex -------------------------------------
struct EdgeCounts {
  std::size_t edges = 0, boundary = 0, nonmanifold = 0;
  EdgeCounts& operator+=(const EdgeCounts& o) {
    edges += o.edges;
    boundary += o.boundary;
    nonmanifold += o.nonmanifold;
    return *this;
  }
};

// Undirected edges, grouped by their lower vertex; each bucket lists the upper vertices,
// so equal runs after sorting are the uses of one edge. (Edges from a vertex to itself,
// in triangles with a repeated vertex, are not edges.)
void measure_edges(const Mesh& mesh, QualityReport& report) {
  const std::uint32_t* t = mesh.triangles.data();
  auto emit_edges = [t](std::size_t f, auto&& emit) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[3 * f + k], b = t[3 * f + (k + 1) % 3];
      if (a != b) emit(std::min(a, b), std::max(a, b));
    }
  };
  auto count_uses = [](std::uint32_t* items, std::size_t n) {
    std::sort(items, items + n);
    EdgeCounts c;
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i + 1;
      while (j < n && items[j] == items[i]) ++j;
      ++c.edges;
      c.boundary += j - i == 1;
      c.nonmanifold += j - i > 2;
      i = j;
    }
    return c;
  };
  const EdgeCounts c = detail::reduce_buckets<EdgeCounts, std::uint32_t>(mesh.vertex_count(), mesh.triangle_count(), emit_edges, count_uses);
  report.edges = c.edges;
  report.boundary_edges = c.boundary;
  report.nonmanifold_edges = c.nonmanifold;
}

void count_unreferenced(const Mesh& mesh, QualityReport& report) {
  const std::size_t n = mesh.vertex_count();
  std::unique_ptr<std::atomic<std::uint8_t>[]> used(new std::atomic<std::uint8_t>[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) used[v].store(0, std::memory_order_relaxed);
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.triangles.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) used[mesh.triangles[i]].store(1, std::memory_order_relaxed);
  });
  report.unreferenced_vertices = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t acc) {
        for (std::size_t v = r.begin(); v != r.end(); ++v) acc += used[v].load(std::memory_order_relaxed) == 0;
        return acc;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
}

// ---- duplicate vertices ---------------------------------------------------------------------
// A point's position bits (-0 made +0: the same place) and its index. Carrying the
// position in the item means grouping never loads positions at random.
struct PositionItem {
  std::uint32_t x, y, z, index;
  bool same_place(const PositionItem& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const PositionItem& o) const {
    return x != o.x ? x < o.x : y != o.y ? y < o.y : z != o.z ? z < o.z : index < o.index;
  }
};

PositionItem position_item(const float* xyz, std::size_t index) {
  std::uint32_t b[3];
  for (int k = 0; k < 3; ++k) {
    const float f = xyz[3 * index + k] == 0.0f ? 0.0f : xyz[3 * index + k];
    std::memcpy(&b[k], &f, 4);
  }
  return {b[0], b[1], b[2], static_cast<std::uint32_t>(index)};
}

// The splitmix64 finalizer: every input bit affects every output bit.
std::uint64_t mix(std::uint64_t h) {
  h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
  h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
  return h ^ (h >> 31);
}

// Returns how many points repeat an earlier one, and fills first[p] (see
// first_at_same_position) unless first is null: those writes land at random, which makes
// them the slowest part. Points are hashed by position into as many buckets as points;
// sorting a bucket puts equal positions together, lowest index first.
std::size_t group_positions(const float* xyz, std::size_t n, std::uint32_t* first) {
  if (n > UINT32_MAX) throw Error(ErrorCode::Unsupported, "more than 2^32 - 1 points to compare");
  auto emit_point = [&](std::size_t p, auto&& emit) {
    const PositionItem item = position_item(xyz, p);
    const std::uint64_t h = mix(mix((std::uint64_t{item.x} << 32) | item.y) ^ item.z);
    // The high bits of h * n: a uniform bucket in [0, n) without a division.
    emit(static_cast<std::size_t>((static_cast<unsigned __int128>(h) * n) >> 64), item);
  };
  auto group_bucket = [&](PositionItem* items, std::size_t count) {
    std::sort(items, items + count);
    std::size_t duplicates = 0;
    std::uint32_t group_first = 0;
    for (std::size_t k = 0; k < count; ++k) {
      const bool repeat = k > 0 && items[k].same_place(items[k - 1]);
      if (!repeat) group_first = items[k].index;
      if (first) first[items[k].index] = group_first;
      duplicates += repeat;
    }
    return duplicates;
  };
  return detail::reduce_buckets<std::size_t, PositionItem>(n, n, emit_point, group_bucket);
}

void count_duplicates(const Mesh& mesh, QualityReport& report) {
  report.duplicate_vertices = group_positions(mesh.positions.data(), mesh.vertex_count(), nullptr);
}

}  // namespace

void TopologyTally::add_mesh(const Mesh& mesh) {
  QualityReport r;
  measure_edges(mesh, r);
  count_unreferenced(mesh, r);
  count_duplicates(mesh, r);
  vertices_ += mesh.vertex_count();
  triangles_ += mesh.triangle_count();
  edges_ += r.edges;
  boundary_ += r.boundary_edges;
  nonmanifold_ += r.nonmanifold_edges;
  unreferenced_ += r.unreferenced_vertices;
  duplicates_ += r.duplicate_vertices;
}

std::uint64_t TopologyTally::position_key(const std::uint32_t p[3]) {
  return mix(mix((std::uint64_t{p[0]} << 32) | p[1]) ^ p[2]);
}

void TopologyTally::count_edge(std::uint32_t uses) {
  ++edges_;
  boundary_ += uses == 1;
  nonmanifold_ += uses > 2;
}

void TopologyTally::close(std::uint32_t vertex) {
  const auto it = open_.find(vertex);
  if (it == open_.end()) return;
  for (std::uint64_t key : it->second.held_edges) {
    const auto held = held_.find(key);
    if (held == held_.end()) continue;  // counted already, through its other end
    count_edge(held->second);
    held_.erase(held);
  }
  unreferenced_ += !it->second.referenced;
  const std::uint64_t h = position_key(it->second.position);
  for (auto [p, end] = open_positions_.equal_range(h); p != end; ++p)
    if (p->second == vertex) {
      open_positions_.erase(p);
      break;
    }
  open_.erase(it);
}

void TopologyTally::add_piece(const MeshPiece& piece, const std::vector<std::uint32_t>& open,
                              const std::vector<std::uint32_t>& closing) {
  const std::uint64_t first = piece.first_vertex;
  const std::size_t n = piece.vertex_count;
  std::vector<std::uint8_t> stays_open(n, 0), referenced(n, 0);
  for (std::uint32_t v : open) stays_open[v - first] = 1;
  std::vector<std::uint32_t> closing_sorted(closing);
  std::sort(closing_sorted.begin(), closing_sorted.end());
  auto open_after = [&](std::uint32_t v) {
    if (v >= first) return stays_open[v - first] != 0;
    return open_.count(v) != 0 && !std::binary_search(closing_sorted.begin(), closing_sorted.end(), v);
  };

  // Edge uses of this piece, each edge once with its count.
  std::vector<std::uint64_t> keys;
  keys.reserve(3 * piece.triangle_count);
  for (std::size_t t = 0; t < piece.triangle_count; ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = piece.triangles[3 * t + k], b = piece.triangles[3 * t + (k + 1) % 3];
      if (a >= first) referenced[a - first] = 1;
      else if (const auto it = open_.find(a); it != open_.end()) it->second.referenced = true;
      if (a != b) keys.push_back((std::uint64_t(std::min(a, b)) << 32) | std::max(a, b));
    }
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    std::uint32_t uses = std::uint32_t(j - i);
    const std::uint64_t key = keys[i];
    if (const auto held = held_.find(key); held != held_.end()) {
      uses += held->second;
      held_.erase(held);
    }
    const std::uint32_t lo = std::uint32_t(key >> 32), hi = std::uint32_t(key);
    if (open_after(lo) && open_after(hi)) {
      const bool indexed = uses != std::uint32_t(j - i);  // it was held: both ends list it already
      held_[key] = uses;
      if (!indexed) {
        for (std::uint32_t v : {lo, hi}) {
          if (v < first)
            open_[v].held_edges.push_back(key);
          else
            pending_edges_.emplace_back(v, key);
        }
      }
    } else {
      count_edge(uses);
    }
    i = j;
  }

  // This piece's vertices: duplicates against earlier open ones and each other.
  std::unordered_multimap<std::uint64_t, std::uint32_t> local;
  for (std::size_t i = 0; i < n; ++i) {
    const PositionItem item = position_item(piece.positions, i);
    const std::uint32_t bits[3] = {item.x, item.y, item.z};
    const std::uint64_t h = position_key(bits);
    bool repeat = false;
    for (auto [p, end] = open_positions_.equal_range(h); p != end && !repeat; ++p)
      repeat = std::memcmp(open_.at(p->second).position, bits, sizeof bits) == 0;
    for (auto [p, end] = local.equal_range(h); p != end && !repeat; ++p) {
      const PositionItem other = position_item(piece.positions, p->second);
      repeat = other.same_place(item);
    }
    duplicates_ += repeat;
    local.emplace(h, std::uint32_t(i));
    const std::uint32_t id = std::uint32_t(first + i);
    if (stays_open[i]) {
      OpenVertex& o = open_[id];
      std::memcpy(o.position, bits, sizeof bits);
      o.referenced = referenced[i] != 0;
      open_positions_.emplace(h, id);
    } else {
      unreferenced_ += !referenced[i];
    }
  }
  for (const auto& [v, key] : pending_edges_) open_[v].held_edges.push_back(key);
  pending_edges_.clear();
  for (std::uint32_t v : closing) close(v);
  vertices_ += n;
  triangles_ += piece.triangle_count;
}

void TopologyTally::fill(QualityReport& r) const {
  std::size_t edges = edges_, boundary = boundary_, nonmanifold = nonmanifold_, unreferenced = unreferenced_;
  for (const auto& [key, uses] : held_) {
    ++edges;
    boundary += uses == 1;
    nonmanifold += uses > 2;
  }
  for (const auto& [v, o] : open_) unreferenced += !o.referenced;
  r.vertices = std::size_t(vertices_);
  r.triangles = std::size_t(triangles_);
  r.edges = edges;
  r.boundary_edges = boundary;
  r.nonmanifold_edges = nonmanifold;
  r.duplicate_vertices = duplicates_;
  r.unreferenced_vertices = unreferenced;
  r.euler_characteristic = std::int64_t(vertices_) - std::int64_t(edges) + std::int64_t(triangles_);
}

Buffer<std::uint32_t> first_at_same_position(const float* xyz, std::size_t count) {
  Buffer<std::uint32_t> first(count);
  group_positions(xyz, count, first.data());
  return first;
}

}  // namespace eg
