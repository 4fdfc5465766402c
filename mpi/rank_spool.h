// One rank's share of the job's binary PLY on its way to the file, out of memory: the
// rank's pipeline streams its welded mesh into a RankSpool (a MeshSink), which keeps
// the vertices the rank owns as finished PLY vertex records and its triangles in rank-
// local vertex ids, each in a spool file beside the output, and hands each piece's seam
// vertices to the rank's weld (mpi/rank_weld.h). Once the seam ids are exchanged and the
// ranks' offsets known (mpi/mesh_output.h), the records are copied into the job's file
// in bounded chunks, the faces put into global ids as they go. So a rank holds the
// pipeline's pieces in flight and its seam lists, never its mesh part.
//
// With the repair pass (the default mode) the pieces come unrepaired: the spool then
// also keeps every local vertex's grid edge and every triangle's cell, and once the
// pass's changes are known (mpi/rank_repair.h) rewrites the records they touch in place
// (patch), so the rank holds its bad cells and the pass's changes, not its mesh.
//
// A spool file is unlinked as soon as it is opened (its data lives as long as its file
// descriptor): no path is left behind on any exit, a killed rank's included.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "io/mesh_formats.h"
#include "io/mesh_sink.h"
#include "mpi/rank_weld.h"

namespace eg::mpi {

// An anonymous temporary file: appended to (buffered), then read back at any offset.
// Failures throw Error(IoError) "<context>: ...".
class SpoolFile {
 public:
  // Creates `path` (which must not exist) and unlinks it at once.
  SpoolFile(const std::string& path, std::string context);
  ~SpoolFile();
  SpoolFile(const SpoolFile&) = delete;
  SpoolFile& operator=(const SpoolFile&) = delete;

  void append(const char* data, std::size_t size);
  // Writes out the buffered bytes (before reading).
  void flush();
  // Exactly `size` bytes from offset `at` (flushed ones).
  void read(std::uint64_t at, char* out, std::size_t size) const;
  // Overwrites `size` flushed bytes at `at`.
  void write_at(std::uint64_t at, const char* data, std::size_t size);
  std::uint64_t size() const { return size_; }

 private:
  [[noreturn]] void fail(const std::string& what) const;

  int fd_ = -1;
  std::string context_;
  std::string buffer_;
  std::uint64_t size_ = 0;  // appended, flushed or not
};

// Where copied bytes go: `size` bytes at `at`, counted from the start of the block
// (the rank's vertex records, or its face records).
using WriteAt = std::function<void(std::uint64_t at, const char* data, std::size_t size)>;

// Final values of some spooled records, in the file's frame (the repair pass's changes,
// mpi/rank_repair.h: spool_patch).
struct SpoolPatch {
  struct Vertex {
    std::array<float, 3> position{}, normal{};
  };
  struct Triangle {
    std::array<std::uint64_t, 3> corners{};  // grid edges, in the file's winding
    std::uint8_t group = 0;
  };
  std::unordered_map<std::uint64_t, Vertex> vertices;              // by grid edge
  std::unordered_map<std::uint64_t, std::vector<Triangle>> cells;  // by cell id: its triangles in order
  bool empty() const { return vertices.empty() && cells.empty(); }
};

class RankSpool final : public MeshSink {
 public:
  // `prefix`: the spool files are `prefix` + ".vertices" and ".faces" (beside the
  // output, so on its file system; unlinked at once). `context` starts every message
  // ("cannot write out.ply"). `vertex_edges`: the buffer the pipeline appends each
  // piece's new vertices' grid edges to before the piece reaches this sink
  // (BrickRun::vertex_edges); the sink takes the piece's edges from its end and empties
  // it, so it holds one piece's. Every vertex goes through weld.add().
  // `triangle_cells`, when given, is the buffer with each piece's triangle cells at its
  // end (RunRepairKeys::triangle_cells), taken and emptied the same way: the spool then
  // keeps the keys patch() needs (in ".edges" and ".cells"). Without `face_groups` the
  // pieces' face groups are dropped.
  RankSpool(const std::string& prefix, const std::string& context, RankWeld& weld, Buffer<std::uint64_t>& vertex_edges,
            Buffer<std::uint64_t>* triangle_cells = nullptr, bool face_groups = true);

  void append(const MeshPiece& piece) override;
  void finish() override;

  // The fields the rank's records have (io::PieceTally: fixed by the first piece with
  // vertices, and the first with triangles).
  io::RecordLayout layout() const { return tally_.layout(); }
  bool any_vertices() const { return tally_.vertices() > 0; }
  bool any_triangles() const { return tally_.triangles() > 0; }
  std::uint64_t triangles() const { return tally_.triangles(); }
  std::uint64_t vertex_bytes() const { return vertices_.size(); }
  std::uint64_t spooled_bytes() const { return vertices_.size() + faces_.size(); }
  // The largest mesh piece this sink held at once, in bytes (positions, normals,
  // triangles, face groups and edges): what the output path keeps of the mesh.
  std::size_t held_bytes() const { return held_bytes_; }

  // After finish(), with the keys spooled: rewrites the records of the owned vertices on
  // the patch's edges and of the triangles of its cells (a cell's k-th triangle in the
  // spool is its k-th in the patch). Throws Error(Internal) when a patched cell here has
  // another number of triangles, or a corner on an edge without a vertex here.
  void patch(const SpoolPatch& patch);

  // After finish(): the owned vertices' records, as they were formatted, in chunks of
  // at most `chunk` bytes.
  void copy_vertices(const WriteAt& write, std::size_t chunk) const;
  // After finish() and weld.exchange(): the face records in global ids, formatted with
  // `layout` (the job's), in chunks of at most `chunk` bytes of records.
  void copy_faces(const WriteAt& write, io::RecordLayout layout, std::size_t chunk) const;

 private:
  RankWeld& weld_;
  Buffer<std::uint64_t>& edges_;
  io::PieceTally tally_;
  std::string context_;
  SpoolFile vertices_, faces_;
  Buffer<std::uint64_t>* cells_ = nullptr;  // with the keys: the pipeline's triangle cells
  std::unique_ptr<SpoolFile> edge_keys_, cell_keys_;
  const bool face_groups_;
  // Scratch reused across pieces: the owned vertices of one.
  Buffer<float> positions_, normals_;
  std::string raw_;
  std::size_t held_bytes_ = 0;
};

}  // namespace eg::mpi
