// The streaming .ply, .obj and .stl sinks: each piece is formatted by the same record
// formatters as write_mesh and written as it arrives, so a file can be larger than
// memory and equals, byte for byte, write_mesh of the assembled mesh.
//
// All three formats put every vertex before every triangle, but pieces bring both. So
// vertex records go straight to the target's temporary file, and triangle records of
// PLY and OBJ to a nameless scratch file beside it, appended at finish(). Counts known
// only at the end (PLY's element counts, STL's facet count) are patched in place into
// a header of fixed length written first.
#include <memory>
#include <string>

#include "io/atomic_file.h"
#include "io/mesh_formats.h"
#include "io/mesh_sink.h"

namespace eg::io {

namespace {

// Checks and counts pieces, owns the target's temporary file; the formats say what a
// piece and the end write.
class StreamSink : public MeshSink {
 public:
  void append(const MeshPiece& piece) final { write_piece(piece, tally_.check(piece)); }
  void finish() final {
    tally_.finish();
    write_end();
    file_.commit();
  }

 protected:
  explicit StreamSink(const std::string& path) : file_(path), tally_("cannot write " + path) {}
  virtual void write_piece(const MeshPiece& piece, RecordLayout layout) = 0;
  virtual void write_end() = 0;

  AtomicFile file_;
  PieceTally tally_;
};

class PlySink final : public StreamSink {
 public:
  explicit PlySink(const std::string& path) : StreamSink(path), faces_(path) {
    file_.write(ply_header(0, 0, {}));  // the same length as the final header
  }

 private:
  void write_piece(const MeshPiece& piece, RecordLayout layout) override {
    write_vertex_records(bytes_to(file_), piece, layout);
    write_ply_faces(bytes_to(faces_), piece, layout);
  }
  void write_end() override {
    file_.append(faces_);
    file_.write_at(0, ply_header(tally_.vertices(), tally_.triangles(), tally_.layout()));
  }

  ScratchFile faces_;
};

class ObjSink final : public StreamSink {
 public:
  explicit ObjSink(const std::string& path) : StreamSink(path), faces_(path) { file_.write(kObjHeader); }

 private:
  void write_piece(const MeshPiece& piece, RecordLayout layout) override {
    write_obj_vertices(bytes_to(file_), piece, layout);
    write_obj_faces(bytes_to(faces_), piece, layout);
  }
  void write_end() override { file_.append(faces_); }

  ScratchFile faces_;
};

// A facet stores its corners' positions, and a triangle may use vertices of any earlier
// piece: the sink keeps every position in memory (12 bytes per vertex; a closed
// surface has about 2 triangles per vertex, so an eighth of the 100 bytes of STL it
// writes per vertex).
class StlSink final : public StreamSink {
 public:
  explicit StlSink(const std::string& path) : StreamSink(path) { file_.write(stl_header(0, path)); }

 private:
  void write_piece(const MeshPiece& piece, RecordLayout) override {
    positions_.insert(positions_.end(), piece.positions, piece.positions + 3 * piece.vertex_count);
    write_stl_facets(bytes_to(file_), piece, positions_.data());
  }
  void write_end() override { file_.write_at(0, stl_header(tally_.triangles(), file_.path())); }

  Buffer<float> positions_;
};

}  // namespace

std::unique_ptr<MeshSink> streaming_file_sink(const std::string& path, MeshFormat format) {
  switch (format) {
    case MeshFormat::Ply: return std::make_unique<PlySink>(path);
    case MeshFormat::Obj: return std::make_unique<ObjSink>(path);
    case MeshFormat::Stl: return std::make_unique<StlSink>(path);
    case MeshFormat::Drc:
    case MeshFormat::Glb: break;
  }
  throw Error(ErrorCode::Internal, "no streaming writer for " + path);
}

}  // namespace eg::io
