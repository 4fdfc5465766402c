// Welding one rank's mesh into the job's mesh. Each rank welds its own bricks
// (accel/stitcher.h); a vertex on a grid edge that bricks of several ranks share belongs
// to the rank holding the first of those bricks in the global order (the owner rule),
// which is where the single-process stitcher would have numbered it. The others learn
// its global id from the owner: each rank sends its neighbours (mpi/partition.h) only,
// point to point, the (edge, id) pairs of the seam vertices they share; there is no
// all-to-all of the mesh.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "mpi/partition.h"

namespace eg::mpi {

// What the seam exchange moved, for the report.
struct SeamTraffic {
  int neighbours = 0;
  std::uint64_t pairs_sent = 0, pairs_received = 0;
  std::uint64_t bytes_sent = 0, bytes_received = 0;
};

class RankWeld {
 public:
  // `vertex_edges`: the grid edge of each of this rank's welded vertices.
  RankWeld(const BrickPartition& partition, int rank, const Buffer<std::uint64_t>& vertex_edges);

  // Vertices this rank owns (numbered in its local order, which is the global order).
  std::uint64_t own_vertices() const { return own_count_; }
  bool owns(std::size_t local) const { return own_[local] != 0; }

  // Gives the owned vertices their global ids (first_vertex: how many the ranks before
  // own, from MPI_Exscan), then exchanges seam ids with the neighbours. Every rank must
  // call it. A seam vertex its owner did not report (a brick that dropped it because its
  // cells around the edge have NaN corners) throws Error(Unsupported) after the
  // exchange, so no rank is left waiting.
  void exchange(MPI_Comm comm, std::uint64_t first_vertex);

  // The global id of local vertex `local` (after exchange()).
  std::uint64_t global_id(std::size_t local) const { return global_[local]; }
  const SeamTraffic& traffic() const { return traffic_; }

 private:
  struct Shared {
    std::uint64_t key;
    std::uint64_t local;
  };

  const BrickPartition& partition_;
  int rank_;
  std::vector<std::uint8_t> own_;      // per local vertex: 1 when this rank owns it
  std::vector<std::uint64_t> global_;  // local -> global id (after exchange())
  std::uint64_t own_count_ = 0;
  std::vector<int> neighbours_;
  std::vector<std::vector<Shared>> send_;  // per neighbour: own vertices it shares
  std::vector<Shared> foreign_;            // vertices an earlier rank owns
  SeamTraffic traffic_;
};

}  // namespace eg::mpi
