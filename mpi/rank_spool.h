// One rank's share of the job's mesh file (.ply, .obj, .stl) on its way to the file, out
// of memory: the rank's pipeline streams its welded mesh into a RankSpool (a MeshSink),
// which keeps its triangles in rank-local vertex ids and, for a format with a vertex
// section (PLY, OBJ), the vertices the rank owns as finished binary PLY vertex records,
// or, for STL, whose facets carry their corners' positions, every local vertex's
// position (foreign ones too: the rank computed them as their owner did), each in a
// spool file beside the output, and hands each piece's seam vertices to the rank's weld
// (mpi/rank_weld.h). Once the seam ids are exchanged and the ranks' offsets known
// (mpi/mesh_output.h), the spool hands its records back in bounded chunks, the faces in
// global ids, for the format's writer to copy into the job's file. So a rank holds the
// pipeline's pieces in flight, its seam lists and (STL) a bounded cache of positions,
// never its mesh part.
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

// The positions of a spool file of position records (binary PLY vertex records without
// normals: little-endian float32 x, y, z), by record index, read a block at a time into
// a few direct-mapped slots. A run of a rank's triangles uses mostly recent vertices
// (its bricks' and their earlier neighbours'), which the slots hold; a far one costs a
// block read. So what it holds is bounded by the slots, whatever the file's size.
class PositionCache {
 public:
  static constexpr std::size_t kBlockVertices = 4096, kSlots = 128;  // 6 MiB at most
  // `count`: the records in `file` (flushed).
  PositionCache(const SpoolFile& file, std::uint64_t count, std::size_t block_vertices = kBlockVertices,
                std::size_t slots = kSlots);
  // x, y, z of record `index` (< count), valid until the next call.
  const float* at(std::uint64_t index);
  // The bytes its slots took at most, and what it read from the file.
  std::size_t held_bytes() const { return held_bytes_; }
  std::uint64_t bytes_read() const { return bytes_read_; }

 private:
  const SpoolFile& file_;
  std::uint64_t count_;
  std::size_t block_;
  std::vector<std::uint64_t> tags_;  // per slot: the block it holds, or ~0
  std::vector<Buffer<float>> slots_;
  std::string raw_;
  std::size_t held_bytes_ = 0;
  std::uint64_t bytes_read_ = 0;
};

// What a spool keeps of the vertices: the owned ones' records, in the job's layout, for
// a vertex section (PLY, OBJ); or every local vertex's position, for facets (STL).
enum class SpoolVertices { Owned, All };

// Hands over one chunk of a spool's records (a piece of the rank's part), on the thread
// that asked for them.
using VisitPiece = std::function<void(const MeshPiece& piece)>;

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
  // pieces' face groups are dropped. `kept`: what the ".vertices" spool keeps.
  RankSpool(const std::string& prefix, const std::string& context, RankWeld& weld, Buffer<std::uint64_t>& vertex_edges,
            Buffer<std::uint64_t>* triangle_cells = nullptr, bool face_groups = true,
            SpoolVertices kept = SpoolVertices::Owned);

  void append(const MeshPiece& piece) override;
  void finish() override;

  // The fields the rank's records have (io::PieceTally: fixed by the first piece with
  // vertices, and the first with triangles).
  io::RecordLayout layout() const { return tally_.layout(); }
  SpoolVertices kept() const { return kept_; }
  bool any_vertices() const { return tally_.vertices() > 0; }
  bool any_triangles() const { return tally_.triangles() > 0; }
  std::uint64_t triangles() const { return tally_.triangles(); }
  std::uint64_t vertex_bytes() const { return vertices_.size(); }  // the ".vertices" spool's
  std::uint64_t spooled_bytes() const { return vertices_.size() + faces_.size(); }
  // The largest mesh piece this sink held at once, in bytes (positions, normals,
  // triangles, face groups and edges): what the output path keeps of the mesh.
  std::size_t held_bytes() const { return held_bytes_; }

  // After finish(), with the keys spooled: rewrites the records of the kept vertices on
  // the patch's edges (owned, or all: SpoolVertices) and of the triangles of its cells (a cell's k-th triangle in the
  // spool is its k-th in the patch). Throws Error(Internal) when a patched cell here has
  // another number of triangles, or a corner on an edge without a vertex here.
  void patch(const SpoolPatch& patch);

  // After finish(), SpoolVertices::Owned: the owned vertices' records, as they were
  // formatted (binary PLY), in chunks of at most `chunk` bytes, to `write` on this thread.
  void copy_vertices(const io::WriteBytes& write, std::size_t chunk) const;
  // The same records decoded: pieces of at most `most` vertices, positions and (when the
  // rank's records have them) normals, no triangles.
  void visit_vertices(const VisitPiece& visit, std::size_t most) const;
  // After finish() and weld.exchange(): the triangles in global ids, with their face
  // groups when `face_groups` (the job's layout: the rank's must agree), pieces of at
  // most `most` triangles and no vertices.
  void visit_triangles(const VisitPiece& visit, bool face_groups, std::size_t most) const;
  // After finish(), SpoolVertices::All: the triangles with their corners' positions,
  // pieces of at most `most` triangles, each of its own three vertices (triangle t is
  // vertices 3t, 3t + 1, 3t + 2 of the piece's positions). Updates the cache figures.
  void visit_facets(const VisitPiece& visit, std::size_t most);
  // The position cache's figures of the last visit_facets (PositionCache).
  std::size_t position_cache_bytes() const { return cache_held_bytes_; }
  std::uint64_t position_bytes_read() const { return cache_bytes_read_; }

 private:
  RankWeld& weld_;
  Buffer<std::uint64_t>& edges_;
  io::PieceTally tally_;
  std::string context_;
  SpoolFile vertices_, faces_;
  Buffer<std::uint64_t>* cells_ = nullptr;  // with the keys: the pipeline's triangle cells
  std::unique_ptr<SpoolFile> edge_keys_, cell_keys_;
  const bool face_groups_;
  const SpoolVertices kept_;
  std::size_t cache_held_bytes_ = 0;
  std::uint64_t cache_bytes_read_ = 0;
  // Scratch reused across pieces: the owned vertices of one.
  Buffer<float> positions_, normals_;
  std::string raw_;
  std::size_t held_bytes_ = 0;

  // The fields of the ".vertices" spool's records: the rank's (Owned), positions only (All).
  io::RecordLayout vertex_layout() const;
  // The spooled triangles in order, `most` at a time: their count, their rank-local ids
  // (3 each, the visitor may rewrite them) and face groups (null without).
  using LocalTriangles = std::function<void(std::size_t n, Buffer<std::uint32_t>& local, const std::uint8_t* groups)>;
  void visit_local_triangles(std::size_t most, const LocalTriangles& visit) const;
};

}  // namespace eg::mpi
