// The parallel driver shared by the grid kernels (engine/marching_cubes.cpp,
// engine/marching_tetrahedra.cpp): a pass over the x-rows of a volume in oneTBB chunks,
// with per-chunk scratch, progress, cancellation and the guard statistics.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <utility>

#include "edgegroups/edgegroups.h"
#include "engine/progress.h"

namespace eg {

// Sums what the cut policies' guards did, chunk by chunk (order-independent, so the
// totals are the same for any thread count).
class StatsTally {
 public:
  void add(const ExtractStats& t) {
    if (t.vertices_moved == 0 && t.flat_gradients == 0) return;
    std::lock_guard<std::mutex> lock(mutex_);
    total_.merge_guards(t);
  }
  const ExtractStats& total() const { return total_; }

 private:
  std::mutex mutex_;
  ExtractStats total_;
};

// The output at its exact final size, allocated once and not zero-filled: the workers
// that fill it touch its pages first.
inline Mesh allocate_mesh(std::size_t vertices, std::size_t triangles, bool normals, bool face_groups) {
  Mesh mesh;
  mesh.positions.resize(3 * vertices);
  if (normals) mesh.normals.resize(3 * vertices);
  mesh.triangles.resize(3 * triangles);
  if (face_groups) mesh.face_groups.resize(triangles);
  return mesh;
}

// Pass 3 of the grid kernels: the first vertex and triangle of every row, from per-row
// counts (serial: one addition per row, so the order is fixed). Returns the totals;
// throws Error(Unsupported) when the vertices would not fit 32-bit indices.
template <class VertexCount, class TriangleCount>
std::pair<std::size_t, std::size_t> row_offsets(std::size_t rows, const VertexCount& vertices_of,
                                                const TriangleCount& triangles_of, Buffer<std::uint64_t>& vertex_base,
                                                Buffer<std::uint64_t>& triangle_base) {
  vertex_base.resize(rows);
  triangle_base.resize(rows);
  std::uint64_t v = 0, t = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    vertex_base[r] = v;
    triangle_base[r] = t;
    v += vertices_of(r);
    t += triangles_of(r);
  }
  if (v > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::Unsupported, "the mesh would have " + std::to_string(v) +
                                            " vertices, more than 32-bit indices allow; extract a sub-volume");
  return {std::size_t(v), std::size_t(t)};
}

// Runs body(row, scratch) for rows [0, rows): chunks of about grain rows in parallel,
// each with scratch = make_scratch(), then done(scratch). Throws Error(Cancelled) when
// the progress callback asked to stop.
template <class MakeScratch, class Body, class Done>
void for_each_row(std::int64_t rows, std::int64_t grain, ProgressReporter& progress, const MakeScratch& make_scratch,
                  const Body& body, const Done& done) {
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, std::max<std::int64_t>(1, grain)),
                    [&](const tbb::blocked_range<std::int64_t>& range) {
                      if (progress.cancelled()) return;
                      auto scratch = make_scratch();
                      for (std::int64_t r = range.begin(); r != range.end(); ++r) body(r, scratch);
                      done(scratch);
                      progress.advance(double(range.size()));
                    });
  progress.check();
}

}  // namespace eg
