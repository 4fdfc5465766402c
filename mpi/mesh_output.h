// Writing the job's mesh. Binary PLY, OBJ and binary STL are written with MPI-IO without
// any rank holding its part: every rank's pipeline streams its mesh into a spool
// (mpi/rank_spool.h: its triangles in rank-local ids, and its owned vertices as finished
// PLY vertex records, or for STL every local vertex's position, in unlinked files
// beside the target); then each rank knows the bytes of its share of each section of
// the file (PLY: the vertex records, then the face records; OBJ: the "v" lines, then the
// "f" lines, counted by formatting them once, their lengths depending on the numbers;
// STL: the facets), its offsets come from MPI_Exscan, and every rank copies its spool
// into the file in chunks of 8 MiB, formatted as they go by the single-process writer's
// record formatters (io/mesh_formats.h: faces in global ids, mpi/rank_weld.h; STL
// facets with their corners' positions, read through a bounded cache), rank 0 the
// header too (PLY's and STL's with the job's totals), so the file is byte-identical to
// the single-process one. .drc (the Draco encoder takes the whole mesh) and .glb are
// gathered to rank 0 (mpi/rank_part.h) and written there by the single-process sink
// (rank 0 then holds the whole mesh). Either way the bytes go to a temporary file
// beside the target that rank 0 renames over it once every rank is done, and removes
// otherwise. A pieces directory (io/precomputed_mesh.h): every rank spools its bricks'
// fragments (mpi/rank_fragments.h) and copies them into the data file at their offsets
// in the Z-curve order (known from every rank's fragment coordinates and sizes,
// allgathered), and rank 0 writes the manifest.
#pragma once

#include <mpi.h>

#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "io/mesh_formats.h"
#include "io/precomputed_mesh.h"
#include "mpi/rank_part.h"
#include "mpi/rank_spool.h"

namespace eg::mpi {

// The target's temporary file, reserved by rank 0 (the other ranks only know its name):
// removed on destruction unless commit() renamed it over the target.
class OutputReservation {
 public:
  OutputReservation() = default;
  ~OutputReservation();
  OutputReservation(const OutputReservation&) = delete;
  OutputReservation& operator=(const OutputReservation&) = delete;

  // Rank 0: checks that `target` can be written (as io::AtomicFile does, with its
  // messages) and creates the empty temporary file. Throws Error(IoError).
  void reserve(const std::string& target);
  // Collective: every rank learns the temporary file's name.
  void share(MPI_Comm comm, int rank);
  // Rank 0: renames the temporary file over the target. Throws Error(IoError).
  void commit();

  const std::string& temporary() const { return temporary_; }

 private:
  std::string target_, temporary_;
  bool owner_ = false;  // this rank created the file
};

// The formats written from the ranks' spools (write_spooled): .ply, .obj, .stl.
bool is_spooled(io::MeshFormat format);

// Collective: every rank's spooled records (finished, and its weld exchanged; a spool
// keeping SpoolVertices::All for STL, Owned otherwise) into the (reserved, empty) file
// `temporary` as one `format` file (is_spooled) of the job's totals; `target` names the
// output in the messages of a header that cannot hold them (STL: 2^32 - 1 facets),
// thrown alike on every rank. Holds a few 8 MiB chunks besides the spool (and for STL
// its PositionCache). A file size limit gives EFBIG here, not SIGXFSZ (ignored from the
// first call on); the environment variable EG_MPI_TEST_FILE_SIZE_LIMIT (bytes), for
// tests, sets one before the copy. Throws Error(IoError) on the ranks whose writes (or
// spool reads) failed, after every rank has made the same MPI-IO calls.
void write_spooled(MPI_Comm comm, const std::string& temporary, const std::string& target, io::MeshFormat format,
                   RankSpool& spool, std::uint64_t total_vertices, std::uint64_t total_triangles);
// write_spooled of a binary PLY.
void write_ply_streamed(MPI_Comm comm, const std::string& temporary, RankSpool& spool, std::uint64_t total_vertices,
                        std::uint64_t total_triangles);

// Collective: every rank's fragments, spooled one after another in the order of its
// entries `mine` (mpi/rank_fragments.h), into the (reserved, empty) file `temporary` in
// the manifest's order (io::zcurve_order of every rank's entries: with the repair pass
// the ranks' runs are slabs, accel/brick_order.h, so a rank's fragments may lie apart),
// copied in chunks of 8 MiB. Returns every rank's entries in that order, on every rank.
// Throws as write_spooled (and takes its EG_MPI_TEST_FILE_SIZE_LIMIT).
std::vector<io::FragmentEntry> write_fragments_collective(MPI_Comm comm, const std::string& temporary,
                                                          const SpoolFile& spool, const std::vector<io::FragmentEntry>& mine);

// Collective: the parts of every rank, received by rank 0 in rank order (empty on the
// other ranks). A failure mid-transfer ends the job (abort_job, mpi/agreement.h).
std::vector<RankPart> gather_parts(MPI_Comm comm, RankPart part);

// Rank 0: the gathered parts through the single-process file sink into `path`.
void write_gathered(const std::vector<RankPart>& parts, const std::string& path, const MeshWriteOptions& options);

}  // namespace eg::mpi
