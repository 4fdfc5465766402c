// The mesh file formats behind eg::write_mesh / eg::read_mesh (io/mesh_io.cpp picks one
// by extension). Writers get an open AtomicFile and a validated mesh; readers get the
// whole file in memory and the path for their error messages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "edgegroups/edgegroups.h"
#include "io/atomic_file.h"

namespace eg {
class ProgressReporter;  // engine/progress.h
}

namespace eg::io {

enum class MeshFormat { Ply, Obj, Stl, Drc, Glb };
// The format of a mesh file name's extension (any case). Throws Error(InvalidArgument)
// for a missing or unknown extension.
MeshFormat mesh_format_of(const std::string& path);

// ---- the one buffered writer shared by all formats ------------------------------------
// Formats items [begin, end) into out (at most max_item_bytes each) and returns the end
// of what it wrote.
using FormatItems = std::function<char*(std::size_t begin, std::size_t end, char* out)>;
// Where formatted bytes go: the target file, or a scratch file of a streaming writer.
using WriteBytes = std::function<void(const char* data, std::size_t size)>;

// Writes `count` items in order. Blocks of items are formatted in parallel into
// multi-megabyte buffers, and written while the next blocks are being formatted.
void write_items(const WriteBytes& write, std::size_t count, std::size_t max_item_bytes, const FormatItems& format);
inline WriteBytes bytes_to(AtomicFile& file) {
  return [&file](const char* data, std::size_t size) { file.write(data, size); };
}
inline WriteBytes bytes_to(ScratchFile& file) {
  return [&file](const char* data, std::size_t size) { file.write(data, size); };
}

// Little-endian loads and stores (the byte order of binary PLY and STL) for any host.
inline std::uint32_t get_le32(const char* in) {
  unsigned char b[4];
  std::memcpy(b, in, 4);  // compiles to one load on little-endian hosts
  return std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 | std::uint32_t{b[3]} << 24;
}
inline char* put_le32(char* out, std::uint32_t v) {
  const unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                              static_cast<unsigned char>(v >> 16), static_cast<unsigned char>(v >> 24)};
  std::memcpy(out, b, 4);  // compiles to one store on little-endian hosts
  return out + 4;
}
inline char* put_le32(char* out, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  return put_le32(out, v);
}

// ---- writers (mesh already validated) ---------------------------------------------------
// Whole meshes (write_mesh) and streamed pieces (mesh_file_sink, io/mesh_sink.cpp) are
// written by the same record formatters below, so both give byte-identical files.

// What every record of a file carries: fixed by the mesh, or by the first piece with
// vertices (normals) and the first with triangles (face groups).
struct RecordLayout {
  bool normals = false;
  bool face_groups = false;
  bool values = false;  // fixed by the first piece with vertices, as normals
};
RecordLayout layout_of(const Mesh& mesh);

// Vertex records as binary PLY and glTF's vertex buffer both store them: per vertex its
// position, then its normal and value if the layout has them, little-endian float32.
inline std::size_t vertex_record_bytes(RecordLayout layout) {
  return 12 + (layout.normals ? 12 : 0) + (layout.values ? 4 : 0);
}
void write_vertex_records(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout);

// PLY: the header, then a vertex record per vertex, then a face record per triangle.
// The header has the same length for any counts and layout (io/mesh_ply.cpp says why).
std::string ply_header(std::uint64_t vertices, std::uint64_t triangles, RecordLayout layout);
void write_ply_faces(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout);
// The bytes of one binary PLY face record (every one has the same size), for writers
// that place face records at offsets (mpi/mesh_output.h).
std::size_t ply_face_record_bytes(RecordLayout layout);

// OBJ: the header line, then per vertex a "v" line (and its "vn" line), then "f" lines.
extern const std::string_view kObjHeader;
void write_obj_vertices(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout);
void write_obj_faces(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout);

// Binary STL: an 84-byte header with the facet count, then a facet per triangle; facets
// take their corners from `positions` (3 floats per global vertex id). Every facet has
// kStlFacetBytes (its normal, 3 corners, an attribute count), for writers that place
// facets at offsets (mpi/mesh_output.h).
inline constexpr std::size_t kStlFacetBytes = 50;
std::string stl_header(std::uint64_t triangles, const std::string& path);
void write_stl_facets(const WriteBytes& write, const MeshPiece& piece, const float* positions);

void write_ply(AtomicFile& file, const Mesh& mesh);
void write_obj(AtomicFile& file, const Mesh& mesh);
void write_stl(AtomicFile& file, const Mesh& mesh);
// Draco (io/mesh_draco.cpp). Throws Error(InvalidArgument) for draco_bits outside 1..30.
void check_draco_options(const MeshWriteOptions& options, const std::string& path);
void write_drc(AtomicFile& file, const Mesh& mesh, const MeshWriteOptions& options);
// Binary glTF (io/mesh_gltf.cpp). Throws Error(InvalidArgument) for face groups with
// options.draco, Error(Unsupported) past 4 GiB.
void write_glb(AtomicFile& file, const Mesh& mesh, const MeshWriteOptions& options);
// The .glb sink: plain buffers stream through scratch files, Draco collects the mesh.
std::unique_ptr<MeshSink> glb_file_sink(const std::string& path, const MeshWriteOptions& options);

// What write_mesh of a format carries (mesh_format_carries, io/mesh_io.cpp).
MeshFormatInfo format_info(MeshFormat format, const MeshWriteOptions& options);

// Progress of write_mesh: while one is alive, write_items on this thread counts the
// items it writes toward `total` (the mesh's vertices and triangles).
class WriteProgress {
 public:
  WriteProgress(const ProgressCallback& callback, double total);
  ~WriteProgress();
  WriteProgress(const WriteProgress&) = delete;
  WriteProgress& operator=(const WriteProgress&) = delete;
  // Throws Error(Cancelled) once the callback asked to stop.
  void check() const;
  void finish();

 private:
  std::unique_ptr<ProgressReporter> reporter_;
  WriteProgress* previous_;
};

// ---- readers ------------------------------------------------------------------------------
// Throw Error(InvalidInput) "PATH: problem" on malformed or truncated data.
Mesh read_ply(const std::string& path, std::string_view bytes);
Mesh read_obj(const std::string& path, std::string_view bytes);
Mesh read_stl(const std::string& path, std::string_view bytes);
Mesh read_drc(const std::string& path, std::string_view bytes);
Mesh read_glb(const std::string& path, std::string_view bytes);

// The message prefix readers use: "PATH: ".
[[noreturn]] void throw_invalid(const std::string& path, const std::string& problem);

}  // namespace eg::io
