// The topology part of eg::QualityReport (edges, boundary and non-manifold edges,
// duplicate and unreferenced vertices, the Euler characteristic), for a whole mesh at
// once or piece by piece as an out-of-core extraction streams it (one counting rule for
// both).
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

class TopologyTally {
 public:
  // A whole mesh, in parallel in the caller's arena (the mesh must be valid: check_mesh).
  void add_mesh(const Mesh& mesh);

  // One piece of a stream (the MeshPiece contract). A vertex is *open* while later pieces
  // may still use it: `open` lists this piece's new vertices that stay open, `closing`
  // the vertices of earlier pieces that were open until now and no later piece uses
  // (both global ids). Every other vertex is closed once this piece is added. An edge is
  // counted when one of its ends closes; a duplicate vertex is found when the vertex it
  // repeats is in the same piece or still open.
  void add_piece(const MeshPiece& piece, const std::vector<std::uint32_t>& open, const std::vector<std::uint32_t>& closing);

  // The topology fields of a QualityReport (its triangles and vertices come from here
  // too), after the last piece. Vertices still open count as closed.
  void fill(QualityReport& report) const;

 private:
  struct OpenVertex {
    std::uint32_t position[3];  // float bits, -0 as +0
    bool referenced = false;
    std::vector<std::uint64_t> held_edges;  // edges with both ends open, by key
  };
  void count_edge(std::uint32_t uses);
  void close(std::uint32_t vertex);
  static std::uint64_t position_key(const std::uint32_t p[3]);

  std::uint64_t vertices_ = 0, triangles_ = 0;
  std::size_t edges_ = 0, boundary_ = 0, nonmanifold_ = 0, duplicates_ = 0, unreferenced_ = 0;
  std::unordered_map<std::uint32_t, OpenVertex> open_;
  std::unordered_map<std::uint64_t, std::uint32_t> held_;  // edge (lo << 32 | hi) -> uses so far
  std::unordered_multimap<std::uint64_t, std::uint32_t> open_positions_;  // hash of position -> open vertex
  std::vector<std::pair<std::uint32_t, std::uint64_t>> pending_edges_;     // held edges of new vertices
};

// For each of `count` points (x, y, z floats), the lowest index of a point at exactly the
// same position (0 and -0 are one place): point p repeats an earlier one when
// result[p] != p. Parallel; the STL reader welds facet corners with it. Throws
// Error(Unsupported) above 2^32 - 1 points.
Buffer<std::uint32_t> first_at_same_position(const float* xyz, std::size_t count);

}  // namespace eg
