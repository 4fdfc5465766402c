// Triangle quality (radius ratio) and mesh topology (edge use, duplicate and unused
// vertices), parallel throughout: a 10M-triangle mesh takes well under a second.
#include "engine/quality.h"

#include "engine/mesh_check.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

namespace eg {

namespace {

double distance(const Point3d& p, const Point3d& q) {
  const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Point3d point(const Mesh& mesh, std::uint32_t v) {
  const float* p = mesh.positions.data() + 3 * static_cast<std::size_t>(v);
  return {p[0], p[1], p[2]};
}

struct Corners {
  Point3d p, q, r;
};

Corners corners(const Mesh& mesh, std::size_t f) {
  const std::uint32_t* t = mesh.triangles.data() + 3 * f;
  return {point(mesh, t[0]), point(mesh, t[1]), point(mesh, t[2])};
}

struct Shape {
  double quality;
  bool degenerate;  // zero area up to rounding: 2 * area <= 1e-12 * (longest side)^2
};

// Both measures from one computation of the sides. Degenerate is tested squared, with no
// square root: (2 area)^2 <= 1e-24 (longest side)^4 (no under/overflow from float inputs).
Shape shape(const Corners& c) {
  auto squared = [](const Point3d& p, const Point3d& q) {
    const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return dx * dx + dy * dy + dz * dz;
  };
  const double a2 = squared(c.q, c.r), b2 = squared(c.r, c.p), c2 = squared(c.p, c.q);
  const Point3d u{c.q[0] - c.p[0], c.q[1] - c.p[1], c.q[2] - c.p[2]};
  const Point3d v{c.r[0] - c.p[0], c.r[1] - c.p[1], c.r[2] - c.p[2]};
  const Point3d n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double twice_area2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  const double longest2 = std::max({a2, b2, c2});
  return {radius_ratio_from_sides(std::sqrt(a2), std::sqrt(b2), std::sqrt(c2)),
          !(twice_area2 > 1e-24 * longest2 * longest2)};  // NaN coordinates: degenerate
}

// ---- radius ratio statistics ------------------------------------------------------------
struct QualityStats {
  double min = 1.0;
  double sum = 0.0;
  std::size_t below_0_1 = 0;
  std::size_t degenerate = 0;
  std::array<std::size_t, 20> histogram{};

  void join(const QualityStats& o) {
    min = std::min(min, o.min);
    sum += o.sum;
    below_0_1 += o.below_0_1;
    degenerate += o.degenerate;
    for (int b = 0; b < 20; ++b) histogram[b] += o.histogram[b];
  }
};

void measure_triangles(const Mesh& mesh, QualityReport& report) {
  const std::size_t n = mesh.triangle_count();
  if (n == 0) return;
  Buffer<double> q(n);
  // Deterministic reduction: the mean does not depend on the thread count.
  const QualityStats s = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, n, 1 << 14), QualityStats{},
      [&](const tbb::blocked_range<std::size_t>& r, QualityStats s) {
        for (std::size_t f = r.begin(); f != r.end(); ++f) {
          const Shape t = shape(corners(mesh, f));
          const double v = t.quality;
          q[f] = v;
          s.min = std::min(s.min, v);
          s.sum += v;
          s.below_0_1 += v < 0.1;
          s.degenerate += t.degenerate;
          ++s.histogram[histogram_bin(v)];
        }
        return s;
      },
      [](QualityStats a, const QualityStats& b) {
        a.join(b);
        return a;
      });
  report.min = s.min;
  report.mean = s.sum / static_cast<double>(n);
  report.below_0_1 = s.below_0_1;
  report.degenerate = s.degenerate;
  report.histogram = s.histogram;
  const std::size_t k = static_cast<std::size_t>(std::floor(0.01 * static_cast<double>(n - 1)));
  std::nth_element(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(k), q.end());
  report.p01 = q[k];
}

// ---- grouping by key: a parallel two-level counting sort ------------------------------------
// reduce_buckets sums per_bucket(items, count) over buckets [0, bucket_count), where
// emit_all(i, emit) calls emit(bucket, item) for each item that source i contributes.
// emit_all runs several times per source, in parallel. Items come in no particular order.
//
// Atomic per-bucket counters cost more than the whole sort (random cache misses, locked
// adds), so this is an MSD radix sort instead: items are spread over at most 256 coarse
// bucket ranges with per-chunk counts, then each range is sorted into its buckets and
// reduced locally, in cache. Ranges are done in a few rounds, each regenerating the
// items but keeping only its ranges': that is cheaper than first-touching hundreds of
// megabytes at once. The result does not depend on the thread count.
constexpr std::size_t kMaxRanges = 256;
constexpr std::uint64_t kMinRoundBytes = std::uint64_t{32} << 20;
constexpr std::uint64_t kMaxRounds = 4;

template <class Result, class Item, class EmitAll, class PerBucket>
Result reduce_buckets(std::size_t bucket_count, std::size_t source_count, const EmitAll& emit_all,
                      const PerBucket& per_bucket) {
  if (bucket_count == 0 || source_count == 0) return Result{};
  int shift = 0;
  while (((bucket_count - 1) >> shift) >= kMaxRanges) ++shift;
  const std::size_t ranges = ((bucket_count - 1) >> shift) + 1;
  constexpr std::size_t kChunk = std::size_t{1} << 16;
  const std::size_t chunks = (source_count + kChunk - 1) / kChunk;
  auto for_chunks = [&](auto&& body) {
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      const std::size_t end = std::min(source_count, (c + 1) * kChunk);
      for (std::size_t i = c * kChunk; i < end; ++i)
        emit_all(i, [&](std::size_t b, Item item) { body(c, b >> shift, b, item); });
    });
  };

  // cursor[c * ranges + r] counts chunk c's items in range r, then becomes where chunk c
  // puts its next one (a round's ranges are contiguous, chunks in order within a range).
  std::vector<std::uint64_t> cursor(chunks * ranges, 0);
  for_chunks([&](std::size_t c, std::size_t r, std::size_t, Item) { ++cursor[c * ranges + r]; });
  std::vector<std::uint64_t> range_size(ranges, 0);
  for (std::size_t c = 0; c < chunks; ++c)
    for (std::size_t r = 0; r < ranges; ++r) range_size[r] += cursor[c * ranges + r];

  struct Entry {
    std::uint32_t bucket;
    Item item;
  };
  std::uint64_t all = 0;
  for (std::uint64_t size : range_size) all += size;
  const std::uint64_t round_bytes = std::max<std::uint64_t>(kMinRoundBytes, all * sizeof(Entry) / kMaxRounds + 1);
  Buffer<Entry> entries;  // reused by every round
  std::vector<std::uint64_t> range_start(ranges + 1);
  struct Scratch {
    std::vector<std::size_t> start, fill;
    std::vector<Item> items;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  Result result{};
  for (std::size_t r0 = 0, r1 = 0; r0 < ranges; r0 = r1) {
    std::uint64_t total = 0;
    for (; r1 < ranges && (r1 == r0 || (total + range_size[r1]) * sizeof(Entry) <= round_bytes); ++r1) {
      range_start[r1] = total;
      for (std::size_t c = 0; c < chunks; ++c) total += std::exchange(cursor[c * ranges + r1], total);
    }
    range_start[r1] = total;
    entries.clear();  // growing then copies nothing
    entries.resize(total);
    for_chunks([&](std::size_t c, std::size_t r, std::size_t b, Item item) {
      if (r >= r0 && r < r1) entries[cursor[c * ranges + r]++] = {static_cast<std::uint32_t>(b), item};
    });
    // Per range, a counting sort by bucket in per-thread scratch memory.
    result += tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(r0, r1, 1), Result{},
        [&](const tbb::blocked_range<std::size_t>& rr, Result acc) {
          Scratch& s = scratch.local();
          for (std::size_t r = rr.begin(); r != rr.end(); ++r) {
            const std::size_t first = r << shift, count = std::min(bucket_count, (r + 1) << shift) - first;
            const Entry* e = entries.data() + range_start[r];
            const std::size_t n = static_cast<std::size_t>(range_start[r + 1] - range_start[r]);
            s.start.assign(count + 1, 0);
            for (std::size_t i = 0; i < n; ++i) ++s.start[e[i].bucket - first + 1];
            for (std::size_t k = 0; k < count; ++k) s.start[k + 1] += s.start[k];
            s.fill.assign(s.start.begin(), s.start.end() - 1);
            s.items.resize(n);
            for (std::size_t i = 0; i < n; ++i) s.items[s.fill[e[i].bucket - first]++] = e[i].item;
            for (std::size_t k = 0; k < count; ++k)
              acc += per_bucket(s.items.data() + s.start[k], s.start[k + 1] - s.start[k]);
          }
          return acc;
        },
        [](Result a, const Result& b) { return a += b; });
  }
  return result;
}

// ---- edges ----------------------------------------------------------------------------------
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
  const EdgeCounts c = reduce_buckets<EdgeCounts, std::uint32_t>(mesh.vertex_count(), mesh.triangle_count(), emit_edges, count_uses);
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
  return reduce_buckets<std::size_t, PositionItem>(n, n, emit_point, group_bucket);
}

void count_duplicates(const Mesh& mesh, QualityReport& report) {
  report.duplicate_vertices = group_positions(mesh.positions.data(), mesh.vertex_count(), nullptr);
}

}  // namespace

double radius_ratio(const Point3d& p, const Point3d& q, const Point3d& r) noexcept {
  return radius_ratio_from_sides(distance(q, r), distance(r, p), distance(p, q));
}

double radius_ratio(const float* a, const float* b, const float* c) noexcept {
  return radius_ratio(Point3d{a[0], a[1], a[2]}, Point3d{b[0], b[1], b[2]}, Point3d{c[0], c[1], c[2]});
}

Buffer<std::uint32_t> first_at_same_position(const float* xyz, std::size_t count) {
  Buffer<std::uint32_t> first(count);
  group_positions(xyz, count, first.data());
  return first;
}

std::vector<double> triangle_qualities(const Mesh& mesh) {
  check_mesh(mesh, "measure_quality");
  std::vector<double> q(mesh.triangle_count());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, q.size(), 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f != r.end(); ++f) {
      const Corners c = corners(mesh, f);
      q[f] = radius_ratio(c.p, c.q, c.r);
    }
  });
  return q;
}

QualityReport measure_quality(const Mesh& mesh) {
  check_mesh(mesh, "measure_quality");
  QualityReport report;
  report.triangles = mesh.triangle_count();
  report.vertices = mesh.vertex_count();
  measure_triangles(mesh, report);
  measure_edges(mesh, report);
  count_unreferenced(mesh, report);
  count_duplicates(mesh, report);
  report.euler_characteristic = static_cast<std::int64_t>(report.vertices) - static_cast<std::int64_t>(report.edges) +
                                static_cast<std::int64_t>(report.triangles);
  return report;
}

}  // namespace eg
