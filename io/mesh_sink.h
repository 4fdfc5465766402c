// What every mesh sink shares: checking the pieces it receives against the MeshPiece
// contract (include/edgegroups/edgegroups.h) and counting them.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "edgegroups/edgegroups.h"
#include "io/mesh_formats.h"

namespace eg::io {

// Checks pieces in the order they arrive, and finish() once at the end. The layout (do
// vertices carry normals, do triangles carry face groups) is fixed by the first piece
// with vertices and the first with triangles; later pieces must agree, so every record
// of a file has the same fields.
class PieceTally {
 public:
  // `context` starts every message: "cannot write out.ply".
  explicit PieceTally(std::string context) : context_(std::move(context)) {}

  // Throws Error(InvalidArgument) "<context>: piece N ..." when the piece does not start
  // at the next vertex id, a triangle uses an id at or beyond the piece's end, arrays are
  // missing, or its layout differs from the earlier pieces'. A rejected piece is not
  // counted. Returns the layout to write the piece with.
  RecordLayout check(const MeshPiece& piece);
  // Throws Error(InvalidArgument) when called twice.
  void finish();

  std::uint64_t vertices() const noexcept { return vertices_; }
  std::uint64_t triangles() const noexcept { return triangles_; }
  RecordLayout layout() const noexcept { return layout_; }
  bool finished() const noexcept { return finished_; }

 private:
  [[noreturn]] void fail(const std::string& problem) const;

  std::string context_;
  std::uint64_t pieces_ = 0, vertices_ = 0, triangles_ = 0;
  RecordLayout layout_;
  bool normals_known_ = false, groups_known_ = false, finished_ = false;
};

// The sinks that write .ply, .obj and .stl as the pieces arrive (io/mesh_sink_stream.cpp).
std::unique_ptr<MeshSink> streaming_file_sink(const std::string& path, MeshFormat format);

}  // namespace eg::io
