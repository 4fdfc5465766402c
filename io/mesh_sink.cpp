// eg::mesh_file_sink / eg::mesh_memory_sink: the piece checks every sink shares, the
// in-memory sink, and the Draco sink (which collects the mesh and encodes it at the end).
#include "io/mesh_sink.h"

#include <utility>

#include "io/atomic_file.h"

namespace eg {

namespace io {

RecordLayout PieceTally::check(const MeshPiece& piece) {
  if (finished_) fail("piece after finish()");
  if (piece.first_vertex != vertices_)
    fail("piece " + std::to_string(pieces_) + " starts at vertex " + std::to_string(piece.first_vertex) +
         ", expected " + std::to_string(vertices_));
  const std::uint64_t end = vertices_ + piece.vertex_count;
  if (end > UINT32_MAX) fail("piece " + std::to_string(pieces_) + " brings the mesh over 2^32 - 1 vertices");
  if (piece.vertex_count > 0 && !piece.positions) fail("piece " + std::to_string(pieces_) + " has no positions");
  if (piece.triangle_count > 0 && !piece.triangles) fail("piece " + std::to_string(pieces_) + " has no triangles");
  RecordLayout layout = layout_;
  if (piece.vertex_count > 0) {
    const bool normals = piece.normals != nullptr;
    if (normals_known_ && normals != layout.normals)
      fail("piece " + std::to_string(pieces_) + (normals ? " has" : " lacks") + " normals, unlike the pieces before");
    layout.normals = normals;
    const bool values = piece.values != nullptr;
    if (normals_known_ && values != layout.values)
      fail("piece " + std::to_string(pieces_) + (values ? " has" : " lacks") + " values, unlike the pieces before");
    layout.values = values;
  }
  if (piece.triangle_count > 0) {
    const bool groups = piece.face_groups != nullptr;
    if (groups_known_ && groups != layout.face_groups)
      fail("piece " + std::to_string(pieces_) + (groups ? " has" : " lacks") + " face groups, unlike the pieces before");
    layout.face_groups = groups;
  }
  for (std::size_t i = 0; i < 3 * piece.triangle_count; ++i)
    if (piece.triangles[i] >= end)
      fail("piece " + std::to_string(pieces_) + " triangle " + std::to_string(i / 3) + " uses vertex " +
           std::to_string(piece.triangles[i]) + ", but only " + std::to_string(end) + " exist so far");
  // Accepted: count it.
  layout_ = layout;
  normals_known_ = normals_known_ || piece.vertex_count > 0;
  groups_known_ = groups_known_ || piece.triangle_count > 0;
  ++pieces_;
  vertices_ = end;
  triangles_ += piece.triangle_count;
  return layout_;
}

void PieceTally::finish() {
  if (finished_) fail("finish() called twice");
  finished_ = true;
}

void PieceTally::fail(const std::string& problem) const {
  throw Error(ErrorCode::InvalidArgument, context_ + ": " + problem);
}

}  // namespace io

namespace {

// Appends each piece to a caller's Mesh; the mesh is emptied at the start, and again
// if the sink is destroyed before finish().
class MemorySink final : public MeshSink {
 public:
  explicit MemorySink(Mesh& mesh, std::string context = "mesh_memory_sink") : mesh_(mesh), tally_(std::move(context)) {
    mesh_ = Mesh{};
  }
  ~MemorySink() override {
    if (!tally_.finished()) mesh_ = Mesh{};
  }

  void append(const MeshPiece& piece) override {
    const io::RecordLayout layout = tally_.check(piece);
    append_values(mesh_.positions, piece.positions, 3 * piece.vertex_count);
    if (layout.normals) append_values(mesh_.normals, piece.normals, 3 * piece.vertex_count);
    if (layout.values) append_values(mesh_.values, piece.values, piece.vertex_count);
    append_values(mesh_.triangles, piece.triangles, 3 * piece.triangle_count);
    if (layout.face_groups) append_values(mesh_.face_groups, piece.face_groups, piece.triangle_count);
  }
  void finish() override { tally_.finish(); }

 private:
  template <class T>
  static void append_values(Buffer<T>& to, const T* from, std::size_t n) {
    if (n > 0) to.insert(to.end(), from, from + n);
  }

  Mesh& mesh_;
  io::PieceTally tally_;
};

// Draco encodes a whole mesh at once: collect the pieces, encode at finish(). The
// target's temporary file is created first, so a bad path fails before any work.
class DracoSink final : public MeshSink {
 public:
  DracoSink(const std::string& path, const MeshWriteOptions& options)
      : options_((io::check_draco_options(options, path), options)),
        file_(path),
        collect_(mesh_, "cannot write " + path) {}

  void append(const MeshPiece& piece) override { collect_.append(piece); }
  void finish() override {
    collect_.finish();
    io::write_drc(file_, mesh_, options_);
    file_.commit();
  }

 private:
  MeshWriteOptions options_;
  io::AtomicFile file_;
  Mesh mesh_;
  MemorySink collect_;
};

}  // namespace

std::unique_ptr<MeshSink> mesh_file_sink(const std::string& path, const MeshWriteOptions& options) {
  const io::MeshFormat format = io::mesh_format_of(path);
  if (format == io::MeshFormat::Drc) return std::make_unique<DracoSink>(path, options);
  if (format == io::MeshFormat::Glb) return io::glb_file_sink(path, options);
  return io::streaming_file_sink(path, format);
}

std::unique_ptr<MeshSink> mesh_memory_sink(Mesh& mesh) { return std::make_unique<MemorySink>(mesh); }

}  // namespace eg
