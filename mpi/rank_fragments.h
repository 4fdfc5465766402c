// One rank's share of a pieces directory (io/precomputed_mesh.h) on its way to the data
// file, out of memory: the rank's pipeline streams its welded mesh, brick after brick,
// into a FragmentSpool (a MeshSink), which encodes each brick's Draco fragment as soon as
// the stitcher passes the brick on (plain and --no-repair modes: a stitched brick's
// vertices are final) and appends it to a spool file beside the output (unlinked at once,
// mpi/rank_spool.h: SpoolFile). Once every rank is done, the ranks copy their fragments
// into the data file at their offsets (mpi/mesh_output.h: write_fragments_collective)
// and rank 0 writes the manifest from the fragments' coordinates and sizes, gathered as
// metadata.
//
// With the repair pass (the default mode) the pieces come unrepaired: the spool then
// writes each brick's fragment mesh, with its vertices' grid edges and its triangles'
// cells, as a record to a second spool file, and once the pass's changes are known
// (mpi/rank_repair.h) encode_repaired() reads the records back a batch at a time,
// patches them (moved vertices by grid edge; a changed cell's triangles, which keep
// their count and order, by cell) and encodes them: the single process's fragments of
// the repaired mesh, byte for byte, without the rank holding its part.
//
// A fragment needs the positions of the earlier bricks' vertices its triangles use: the
// spool keeps a vertex only while a later brick of the rank's run that shares its grid
// edge has not come yet (as the stitcher keeps its seam ids). The fragments' meshes are
// gathered a few bricks at a time (twice the rank's threads) and encoded in parallel,
// as the single process encodes all of them: so it holds a piece, a few bricks'
// fragments and the seam front of its run, never its mesh part.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "accel/pipeline.h"
#include "edgegroups/edgegroups.h"
#include "engine/brick_grid.h"
#include "io/precomputed_mesh.h"
#include "mpi/rank_spool.h"
#include "mpi/rank_weld.h"

namespace eg::mpi {

class FragmentSpool final : public MeshSink {
 public:
  // `path`: the spool file (created, unlinked at once); `output` names the job's
  // output in every message ("cannot write OUTPUT: ..."). `grid`: the whole grid's bricks; `target`: the fragments' grid; `run`: the rank's
  // bricks in order (BrickRun::bricks). `vertex_edges` and `brick_triangles`: the
  // pipeline's buffers (BrickRun::vertex_edges, ::brick_triangles), appended before each
  // piece reaches this sink: the sink takes the piece's edges from the end of
  // `vertex_edges` and empties it, and the piece's brick from the end of
  // `brick_triangles`. Every vertex goes through weld.add() (for the rank's counts).
  // `threads`: the rank's (the batch of fragments encoded at once is twice that).
  // `triangle_cells`, with the repair pass: the pipeline's buffer with each piece's
  // triangle cells at its end (RunRepairKeys::triangle_cells), taken and emptied the
  // same way; the fragments then wait for encode_repaired().
  FragmentSpool(const std::string& path, const std::string& output, const BrickGrid& grid,
                const io::PrecomputedGrid& target, const std::vector<std::uint32_t>& run, RankWeld& weld,
                Buffer<std::uint64_t>& vertex_edges, const std::vector<BrickTriangles>& brick_triangles, int threads,
                Buffer<std::uint64_t>* triangle_cells = nullptr);

  void append(const MeshPiece& piece) override;
  void finish() override;  // encodes the last batch (or writes the last record), flushes the spool file

  // With the repair pass, after finish(): the recorded fragments patched with the pass's
  // changes (in the pieces' frame: mpi/rank_repair.h, spool_patch), encoded a batch at
  // a time on the rank's threads into the spool file. Error(Internal) when a patched
  // cell's triangles do not match the recorded ones.
  void encode_repaired(const SpoolPatch& patch);

  // The fragments so far, in the run's order (bricks without triangles have none), and
  // the spool file holding their bytes in that order.
  const std::vector<io::FragmentEntry>& entries() const { return entries_; }
  const SpoolFile& file() const { return file_; }
  std::uint64_t triangles() const { return triangles_; }
  // The most this sink held at once, in bytes: a piece (positions, triangles, edges),
  // the kept vertices, the batch's gathered fragment meshes and their encoded bytes.
  std::size_t held_bytes() const { return held_bytes_; }
  // The largest kept-vertex map it had, in bytes (the seam front of the run), and the
  // largest fragment. With the repair pass the records' batch counts as the batch.
  std::size_t kept_vertex_bytes() const { return kept_bytes_; }
  std::size_t largest_fragment_bytes() const { return largest_fragment_; }

 private:
  // One brick's fragment on its way: its own mesh (vertices in order of first use),
  // then its encoded bytes.
  struct Pending {
    Dims coords{0, 0, 0};
    Buffer<float> positions;
    Buffer<std::uint64_t> edges;
    Buffer<std::uint32_t> triangles;
    Buffer<std::uint64_t> cells;  // each triangle's, with the repair pass
    std::string bytes;
    std::size_t mesh_bytes() const {
      return 4 * positions.size() + 8 * edges.size() + 4 * triangles.size() + 8 * cells.size();
    }
  };
  struct Kept {
    float position[3];
    std::uint64_t edge;
    std::uint32_t left;  // later bricks of the run sharing its edge that have not used it
  };

  const BrickGrid& grid_;
  const io::PrecomputedGrid& target_;
  RankWeld& weld_;
  Buffer<std::uint64_t>& edges_;
  const std::vector<BrickTriangles>& bricks_;
  std::string output_;
  SpoolFile file_;
  Buffer<std::uint64_t>* cells_;      // with the repair pass: the pipeline's triangle cells
  std::unique_ptr<SpoolFile> records_;  // likewise: the unrepaired fragment meshes
  std::vector<std::uint64_t> record_ends_;  // each record's end in records_
  int threads_ = 1;
  io::PieceTally tally_;
  std::unordered_map<std::int64_t, std::size_t> place_;  // brick -> its place in the run
  std::unordered_map<std::uint32_t, Kept> kept_;         // by rank-local vertex id
  std::vector<io::FragmentEntry> entries_;
  std::uint64_t triangles_ = 0;
  std::size_t pieces_ = 0, held_bytes_ = 0, kept_bytes_ = 0, largest_fragment_ = 0;
  std::size_t batch_most_ = 1;
  std::vector<Pending> batch_;
  std::size_t batch_bytes_ = 0;  // the batch's gathered meshes
  // Scratch reused across pieces: the mesh's vertex id -> the fragment's, the earlier
  // bricks' vertices the piece used.
  std::unordered_map<std::uint32_t, std::uint32_t> local_;
  std::vector<std::uint32_t> used_old_;

  // How many bricks of the run after `place` share grid edge `edge`.
  std::uint32_t later_sharers(std::uint64_t edge, std::size_t place) const;
  std::size_t kept_bytes() const;
  // Encodes the batch (in parallel) and appends its fragments to the spool in order.
  void encode_batch();
  // With the repair pass: a fragment mesh to records_, and back.
  void write_record(const Pending& p);
  Pending read_record(std::size_t i) const;
};

}  // namespace eg::mpi
