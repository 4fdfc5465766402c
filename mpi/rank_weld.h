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
  // Vertices come with add(), in local id order (the rank's welded vertices, as its
  // pipeline numbers them). Only the seam vertices are kept (the foreign ones and the
  // own ones a neighbour shares), so the weld's memory follows the rank's seams, not
  // its mesh: an owned vertex's global id is first_vertex plus its local id less the
  // foreign vertices before it.
  RankWeld(const BrickPartition& partition, int rank);
  // The same, with add() of every edge of `vertex_edges` (a mesh held whole).
  RankWeld(const BrickPartition& partition, int rank, const Buffer<std::uint64_t>& vertex_edges);

  // The next local vertex lies on grid edge `edge`: whether this rank owns it.
  bool add(std::uint64_t edge);

  std::uint64_t vertices() const { return count_; }  // added so far
  // Vertices this rank owns (numbered in its local order, which is the global order).
  std::uint64_t own_vertices() const { return count_ - foreign_.size(); }
  bool owns(std::size_t local) const { return foreign_at(local) == foreign_.size(); }
  // The place of owned vertex `local` among the owned ones (its record in the rank's block).
  std::uint64_t own_index(std::size_t local) const;

  // Gives the owned vertices their global ids (first_vertex: how many the ranks before
  // own, from MPI_Exscan), then exchanges seam ids with the neighbours. Every rank must
  // call it, after the last add(). A seam vertex its owner did not report (a brick that
  // dropped it because its cells around the edge have NaN corners) throws
  // Error(Unsupported) after the exchange, so no rank is left waiting.
  void exchange(MPI_Comm comm, std::uint64_t first_vertex);

  // The global id of local vertex `local` (after exchange()).
  std::uint64_t global_id(std::size_t local) const;
  const SeamTraffic& traffic() const { return traffic_; }
  // The bytes the seam lists take (they follow the seams, not the mesh).
  std::size_t held_bytes() const;

 private:
  struct Shared {
    std::uint64_t key;
    std::uint64_t local;
  };
  // The index in foreign_ of local vertex `local`, or foreign_.size() when it is owned.
  std::size_t foreign_at(std::uint64_t local) const;
  // The global id of an owned vertex.
  std::uint64_t own_id(std::uint64_t local) const;

  const BrickPartition& partition_;
  int rank_;
  std::uint64_t count_ = 0, first_ = 0;
  std::vector<int> neighbours_;
  std::vector<std::vector<Shared>> send_;  // per neighbour: own vertices it shares
  std::vector<Shared> foreign_;            // vertices an earlier rank owns, by local id
  std::vector<std::uint64_t> foreign_id_;  // their global ids (after exchange())
  SeamTraffic traffic_;
};

}  // namespace eg::mpi
