// The mesh file formats behind eg::write_mesh / eg::read_mesh (io/mesh_io.cpp picks one
// by extension). Writers get an open AtomicFile and a validated mesh; readers get the
// whole file in memory and the path for their error messages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>

#include "edgegroups/edgegroups.h"
#include "io/atomic_file.h"

namespace eg::io {

// ---- the one buffered writer shared by all formats ------------------------------------
// Formats items [begin, end) into out (at most max_item_bytes each) and returns the end
// of what it wrote.
using FormatItems = std::function<char*(std::size_t begin, std::size_t end, char* out)>;

// Writes `count` items in order. Blocks of items are formatted in parallel into
// multi-megabyte buffers, and written while the next blocks are being formatted.
void write_items(AtomicFile& file, std::size_t count, std::size_t max_item_bytes, const FormatItems& format);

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
void write_ply(AtomicFile& file, const Mesh& mesh);
void write_obj(AtomicFile& file, const Mesh& mesh);
void write_stl(AtomicFile& file, const Mesh& mesh);

// ---- readers ------------------------------------------------------------------------------
// Throw Error(InvalidInput) "PATH: problem" on malformed or truncated data.
Mesh read_ply(const std::string& path, std::string_view bytes);
Mesh read_obj(const std::string& path, std::string_view bytes);
Mesh read_stl(const std::string& path, std::string_view bytes);

// The message prefix readers use: "PATH: ".
[[noreturn]] void throw_invalid(const std::string& path, const std::string& problem);

}  // namespace eg::io
