// Triangle quality (radius ratio) and mesh topology (edge use, duplicate and unused
// vertices), parallel throughout: a 10M-triangle mesh takes well under a second.
#include "engine/quality.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include <tbb/blocked_range.h>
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

// Zero area up to rounding: 2 * area <= 1e-12 * (longest side)^2.
bool is_degenerate(const Corners& c) {
  const Point3d u{c.q[0] - c.p[0], c.q[1] - c.p[1], c.q[2] - c.p[2]};
  const Point3d v{c.r[0] - c.p[0], c.r[1] - c.p[1], c.r[2] - c.p[2]};
  const Point3d n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double twice_area = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const double longest = std::max({distance(c.p, c.q), distance(c.q, c.r), distance(c.r, c.p)});
  return !(twice_area > 1e-12 * longest * longest);  // NaN coordinates count as degenerate
}

void validate(const Mesh& mesh) {
  if (mesh.positions.size() % 3 != 0 || mesh.triangles.size() % 3 != 0 ||
      (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()))
    throw Error(ErrorCode::InvalidArgument, "measure_quality: mesh buffers are not whole x, y, z triples");
  const std::uint32_t max_index = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 1 << 16), std::uint32_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::uint32_t m) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) m = std::max(m, mesh.triangles[i]);
        return m;
      },
      [](std::uint32_t a, std::uint32_t b) { return std::max(a, b); });
  if (!mesh.triangles.empty() && max_index >= mesh.vertex_count())
    throw Error(ErrorCode::InvalidArgument, "measure_quality: a triangle uses vertex " + std::to_string(max_index) +
                                                " but the mesh has " + std::to_string(mesh.vertex_count()) + " vertices");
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
          const Corners c = corners(mesh, f);
          const double v = radius_ratio(c.p, c.q, c.r);
          q[f] = v;
          s.min = std::min(s.min, v);
          s.sum += v;
          s.below_0_1 += v < 0.1;
          s.degenerate += is_degenerate(c);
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

// ---- grouping by key: a parallel counting sort -------------------------------------------
// Bucket b holds items[offsets[b] .. offsets[b + 1]), in no particular order.
struct Buckets {
  Buffer<std::uint64_t> offsets;
  Buffer<std::uint32_t> items;
};

// emit_all(i, emit) calls emit(bucket, item) for each item that source i contributes.
// It runs twice (count, then place), in parallel over i.
template <class EmitAll>
Buckets group_by_bucket(std::size_t bucket_count, std::size_t source_count, const EmitAll& emit_all) {
  std::unique_ptr<std::atomic<std::uint64_t>[]> fill(new std::atomic<std::uint64_t>[bucket_count]);
  const tbb::blocked_range<std::size_t> buckets(0, bucket_count, 1 << 14), sources(0, source_count, 1 << 14);
  tbb::parallel_for(buckets, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t b = r.begin(); b != r.end(); ++b) fill[b].store(0, std::memory_order_relaxed);
  });
  tbb::parallel_for(sources, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      emit_all(i, [&](std::size_t b, std::uint32_t) { fill[b].fetch_add(1, std::memory_order_relaxed); });
  });
  Buckets g;
  g.offsets.resize(bucket_count + 1);
  std::uint64_t total = 0;
  for (std::size_t b = 0; b < bucket_count; ++b) {
    g.offsets[b] = total;
    total += fill[b].load(std::memory_order_relaxed);
    fill[b].store(g.offsets[b], std::memory_order_relaxed);
  }
  g.offsets[bucket_count] = total;
  g.items.resize(total);
  tbb::parallel_for(sources, [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      emit_all(i, [&](std::size_t b, std::uint32_t item) {
        g.items[fill[b].fetch_add(1, std::memory_order_relaxed)] = item;
      });
  });
  return g;
}

// Sums f(bucket's items, their count) over all buckets, in parallel.
template <class Result, class PerBucket>
Result reduce_buckets(Buckets& g, const PerBucket& per_bucket) {
  const std::size_t n = g.offsets.size() - 1;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 1 << 12), Result{},
      [&](const tbb::blocked_range<std::size_t>& r, Result acc) {
        for (std::size_t b = r.begin(); b != r.end(); ++b)
          acc += per_bucket(g.items.data() + g.offsets[b], static_cast<std::size_t>(g.offsets[b + 1] - g.offsets[b]));
        return acc;
      },
      [](Result a, const Result& b) { return a += b; });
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
  Buckets g = group_by_bucket(mesh.vertex_count(), mesh.triangle_count(), [t](std::size_t f, auto&& emit) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[3 * f + k], b = t[3 * f + (k + 1) % 3];
      if (a != b) emit(std::min(a, b), std::max(a, b));
    }
  });
  const EdgeCounts c = reduce_buckets<EdgeCounts>(g, [](std::uint32_t* items, std::size_t n) {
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
  });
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
// The bits of a position, with -0 and 0 made equal (they are the same place).
struct PositionKey {
  std::uint32_t x, y, z;
  bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const PositionKey& o) const {
    return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z);
  }
};

PositionKey position_key(const Mesh& mesh, std::size_t v) {
  std::uint32_t b[3];
  for (int k = 0; k < 3; ++k) {
    const float f = mesh.positions[3 * v + k] == 0.0f ? 0.0f : mesh.positions[3 * v + k];
    std::memcpy(&b[k], &f, 4);
  }
  return {b[0], b[1], b[2]};
}

// Vertices hashed by position into as many buckets as vertices; within a bucket, every
// vertex after the first at a position is a duplicate.
void count_duplicates(const Mesh& mesh, QualityReport& report) {
  const std::size_t n = mesh.vertex_count();
  Buckets g = group_by_bucket(n, n, [&](std::size_t v, auto&& emit) {
    const PositionKey k = position_key(mesh, v);
    std::uint64_t h = (std::uint64_t{k.x} * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t{k.y} * 0xC2B2AE3D27D4EB4Full) ^
                      (std::uint64_t{k.z} * 0x165667B19E3779F9ull);
    h ^= h >> 29;
    emit(static_cast<std::size_t>(h % n), static_cast<std::uint32_t>(v));
  });
  report.duplicate_vertices = reduce_buckets<std::size_t>(g, [&](std::uint32_t* items, std::size_t count) {
    if (count < 2) return std::size_t{0};
    std::sort(items, items + count,
              [&](std::uint32_t a, std::uint32_t b) { return position_key(mesh, a) < position_key(mesh, b); });
    std::size_t duplicates = 0;
    for (std::size_t i = 1; i < count; ++i) duplicates += position_key(mesh, items[i]) == position_key(mesh, items[i - 1]);
    return duplicates;
  });
}

}  // namespace

double radius_ratio(const Point3d& p, const Point3d& q, const Point3d& r) noexcept {
  const double a = distance(q, r), b = distance(r, p), c = distance(p, q);
  if (!(a > 0 && b > 0 && c > 0)) return 0.0;
  const double ratio = (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c);
  return ratio > 0 ? std::min(ratio, 1.0) : 0.0;  // rounding can leave [0, 1]; NaN -> 0
}

double radius_ratio(const float* a, const float* b, const float* c) noexcept {
  return radius_ratio(Point3d{a[0], a[1], a[2]}, Point3d{b[0], b[1], b[2]}, Point3d{c[0], c[1], c[2]});
}

std::vector<double> triangle_qualities(const Mesh& mesh) {
  validate(mesh);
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
  validate(mesh);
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
