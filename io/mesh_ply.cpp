// PLY: we write binary little-endian; we read ascii and both binary byte orders, any
// scalar types, any other elements and properties (skipped), and polygon faces (fans).
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "io/mesh_formats.h"
#include "io/text_excerpt.h"

namespace eg::io {

// ---------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------
namespace {

// The header is padded to the length of the longest one (normals, face groups and
// 20-digit counts), with spaces at the end of its comment line: a streaming writer
// (io/mesh_sink_stream.cpp) reserves it before the counts are known and overwrites it in place
// at the end, and a whole-mesh write gives the same bytes.
std::string ply_header_with_padding(std::uint64_t vertices, std::uint64_t triangles, RecordLayout layout,
                                std::size_t padding) {
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by edgegroups";
  header.append(padding, ' ');
  header += "\nelement vertex " + std::to_string(vertices) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (layout.normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (layout.values) header += "property float value\n";  // the --values volume at the vertex
  header += "element face " + std::to_string(triangles) + "\n";
  header += "property list uchar uint vertex_indices\n";
  if (layout.face_groups) header += "property uchar edge_group\n";  // the triangle's edge group (0-7)
  header += "end_header\n";
  return header;
}

constexpr std::size_t kFaceBytes = 13, kGroupBytes = 1;

}  // namespace

std::string ply_header(std::uint64_t vertices, std::uint64_t triangles, RecordLayout layout) {
  static const std::size_t longest = ply_header_with_padding(UINT64_MAX, UINT64_MAX, {true, true, true}, 0).size();
  const std::size_t length = ply_header_with_padding(vertices, triangles, layout, 0).size();
  return ply_header_with_padding(vertices, triangles, layout, longest - length);
}

void write_vertex_records(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout) {
  const float* p = piece.positions;
  const float* n = piece.normals;
  const float* value = piece.values;
  write_items(write, piece.vertex_count, vertex_record_bytes(layout), [&](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t v = begin; v != end; ++v) {
      for (int k = 0; k < 3; ++k) out = put_le32(out, p[3 * v + k]);
      if (layout.normals)
        for (int k = 0; k < 3; ++k) out = put_le32(out, n[3 * v + k]);
      if (layout.values) out = put_le32(out, value[v]);
    }
    return out;
  });
}

std::size_t ply_face_record_bytes(RecordLayout layout) { return kFaceBytes + (layout.face_groups ? kGroupBytes : 0); }

void write_ply_faces(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout) {
  const std::uint32_t* t = piece.triangles;
  const std::uint8_t* g = piece.face_groups;
  const std::size_t bytes = ply_face_record_bytes(layout);
  write_items(write, piece.triangle_count, bytes, [&](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t f = begin; f != end; ++f) {
      *out++ = 3;
      for (int k = 0; k < 3; ++k) out = put_le32(out, t[3 * f + k]);
      if (layout.face_groups) *out++ = char(g[f]);
    }
    return out;
  });
}

void write_ply(AtomicFile& file, const Mesh& mesh) {
  const RecordLayout layout = layout_of(mesh);
  const MeshPiece piece = whole_piece(mesh);
  file.write(ply_header(mesh.vertex_count(), mesh.triangle_count(), layout));
  write_vertex_records(bytes_to(file), piece, layout);
  write_ply_faces(bytes_to(file), piece, layout);
}

// ---------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------
namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Type> parse_type(const std::string& s) {
  if (s == "char" || s == "int8") return Type::Int8;
  if (s == "uchar" || s == "uint8") return Type::UInt8;
  if (s == "short" || s == "int16") return Type::Int16;
  if (s == "ushort" || s == "uint16") return Type::UInt16;
  if (s == "int" || s == "int32") return Type::Int32;
  if (s == "uint" || s == "uint32") return Type::UInt32;
  if (s == "float" || s == "float32") return Type::Float32;
  if (s == "double" || s == "float64") return Type::Float64;
  return std::nullopt;
}

std::size_t type_size(Type t) {
  switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
  }
  return 0;
}

bool is_integer(Type t) { return t != Type::Float32 && t != Type::Float64; }

struct Property {
  std::string name;
  Type type = Type::Float32;  // the item type for lists
  bool list = false;
  Type count_type = Type::UInt8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Encoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct Header {
  Encoding encoding = Encoding::Ascii;
  std::vector<Element> elements;
  std::size_t body = 0;  // offset of the first byte after end_header
};

std::vector<std::string> split_words(std::string_view line) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.emplace_back(line.substr(start, i - start));
  }
  return words;
}

Header parse_header(const std::string& path, std::string_view bytes) {
  if (bytes.substr(0, 4) != "ply\n" && bytes.substr(0, 5) != "ply\r\n") throw_invalid(path, "not a PLY file (no 'ply' magic line)");
  Header h;
  bool have_format = false;
  std::size_t pos = 0;
  for (int line_no = 1;; ++line_no) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) throw_invalid(path, "header has no end_header line (truncated?)");
    const std::vector<std::string> w = split_words(bytes.substr(pos, eol - pos));
    pos = eol + 1;
    auto bad = [&](const std::string& what) { throw_invalid(path, "header line " + std::to_string(line_no) + ": " + what); };
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info" || (line_no == 1 && w[0] == "ply")) continue;
    if (w[0] == "end_header") break;
    if (w[0] == "format") {
      if (w.size() != 3) bad("expected 'format <encoding> 1.0'");
      if (w[1] == "ascii") h.encoding = Encoding::Ascii;
      else if (w[1] == "binary_little_endian") h.encoding = Encoding::BinaryLittleEndian;
      else if (w[1] == "binary_big_endian") h.encoding = Encoding::BinaryBigEndian;
      else bad("unknown format '" + excerpt(w[1]) + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) bad("expected 'element <name> <count>'");
      Element e;
      e.name = w[1];
      const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size()) bad("bad element count '" + excerpt(w[2]) + "'");
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) bad("property before any element");
      Property p;
      const bool list = w.size() == 5 && w[1] == "list";
      if (!list && w.size() != 3) bad("expected 'property <type> <name>' or 'property list <count type> <type> <name>'");
      const std::string& type = list ? w[3] : w[1];
      const auto t = parse_type(type);
      if (!t) bad("unknown property type '" + excerpt(type) + "'");
      p.type = *t;
      if (list) {
        const auto c = parse_type(w[2]);
        if (!c || !is_integer(*c)) bad("list count type must be an integer type, not '" + excerpt(w[2]) + "'");
        p.list = true;
        p.count_type = *c;
      }
      p.name = w.back();
      h.elements.back().properties.push_back(std::move(p));
    } else {
      bad("unexpected '" + excerpt(w[0]) + "'");
    }
  }
  if (!have_format) throw_invalid(path, "header has no format line");
  h.body = pos;
  return h;
}

// Where a reader is, for its messages.
struct Context {
  const std::string& path;
  const Element* element = nullptr;
  std::uint64_t record = 0;

  [[noreturn]] void fail(const std::string& problem) const {
    throw_invalid(path, "element '" + excerpt(element->name) + "' record " + std::to_string(record) + " of " +
                            std::to_string(element->count) + ": " + problem);
  }
};

// Values of a binary body, in the file's byte order.
class BinarySource {
 public:
  BinarySource(std::string_view body, bool swap, const Context& ctx)
      : p_(body.data()), end_(body.data() + body.size()), swap_(swap), ctx_(ctx) {}

  double scalar(Type t) {
    switch (t) {
      case Type::Int8: return load<std::int8_t>();
      case Type::UInt8: return load<std::uint8_t>();
      case Type::Int16: return load<std::int16_t>();
      case Type::UInt16: return load<std::uint16_t>();
      case Type::Int32: return load<std::int32_t>();
      case Type::UInt32: return load<std::uint32_t>();
      case Type::Float32: return load<float>();
      case Type::Float64: return load<double>();
    }
    return 0;
  }
  std::int64_t integer(Type t) {
    switch (t) {
      case Type::Int8: return load<std::int8_t>();
      case Type::UInt8: return load<std::uint8_t>();
      case Type::Int16: return load<std::int16_t>();
      case Type::UInt16: return load<std::uint16_t>();
      case Type::Int32: return load<std::int32_t>();
      case Type::UInt32: return load<std::uint32_t>();
      default: ctx_.fail("expected an integer type");
    }
  }
  void skip(Type t, std::uint64_t n = 1) {
    const std::uint64_t size = type_size(t);
    if (n > static_cast<std::uint64_t>(end_ - p_) / size) ctx_.fail("data ends early (truncated file?)");
    p_ += n * size;
  }
  // Bytes after the last value read.
  std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  template <class T>
  T load() {
    if (static_cast<std::size_t>(end_ - p_) < sizeof(T)) ctx_.fail("data ends early (truncated file?)");
    unsigned char b[sizeof(T)];
    std::memcpy(b, p_, sizeof(T));
    if (swap_) std::reverse(b, b + sizeof(T));
    p_ += sizeof(T);
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }

  const char* p_;
  const char* end_;
  bool swap_;
  const Context& ctx_;
};

// Values of an ascii body: whitespace-separated numbers (line breaks carry no meaning).
class AsciiSource {
 public:
  AsciiSource(std::string_view body, const Context& ctx) : p_(body.data()), end_(body.data() + body.size()), ctx_(ctx) {}

  double scalar(Type t) {
    const std::string_view s = token();
    if (t == Type::Float32) return parse<float>(s);  // float directly: no double rounding
    return parse<double>(s);
  }
  std::int64_t integer(Type) { return parse<std::int64_t>(token()); }
  void skip(Type, std::uint64_t n = 1) {
    for (std::uint64_t i = 0; i < n; ++i) token();
  }
  // Characters other than blanks after the last value read.
  std::size_t left() {
    while (p_ != end_ && is_space(*p_)) ++p_;
    return static_cast<std::size_t>(end_ - p_);
  }

 private:
  std::string_view token() {
    while (p_ != end_ && is_space(*p_)) ++p_;
    if (p_ == end_) ctx_.fail("data ends early (truncated file?)");
    const char* start = p_;
    while (p_ != end_ && !is_space(*p_)) ++p_;
    return {start, static_cast<std::size_t>(p_ - start)};
  }
  template <class T>
  T parse(std::string_view s) {
    T v{};
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size()) ctx_.fail("bad number '" + excerpt(s) + "'");
    return v;
  }
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

  const char* p_;
  const char* end_;
  const Context& ctx_;
};

template <class Source>
std::uint64_t list_length(Source& src, const Property& p, const Context& ctx) {
  const std::int64_t n = src.integer(p.count_type);
  if (n < 0) ctx.fail("negative list length " + std::to_string(n));
  return static_cast<std::uint64_t>(n);
}

template <class Source>
void skip_property(Source& src, const Property& p, const Context& ctx) {
  if (p.list)
    src.skip(p.type, list_length(src, p, ctx));
  else
    src.skip(p.type);
}

// The vertex properties we keep, as slots 0..6 of a record; -1: skipped.
int vertex_slot(const Property& p) {
  static const char* const kNames[7] = {"x", "y", "z", "nx", "ny", "nz", "value"};
  if (p.list) return -1;
  for (int k = 0; k < 7; ++k)
    if (p.name == kNames[k]) return k;
  return -1;
}

template <class Source>
void read_vertices(Source& src, const Element& e, bool normals, bool values, Context& ctx, Mesh& mesh) {
  std::vector<int> slot;
  for (const Property& p : e.properties) slot.push_back(vertex_slot(p));
  mesh.positions.resize(3 * e.count);
  if (normals) mesh.normals.resize(3 * e.count);
  if (values) mesh.values.resize(e.count);
  for (ctx.record = 0; ctx.record < e.count; ++ctx.record) {
    float v[7] = {};
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      if (slot[i] < 0)
        skip_property(src, e.properties[i], ctx);
      else
        v[slot[i]] = static_cast<float>(src.scalar(e.properties[i].type));
    }
    std::copy(v, v + 3, mesh.positions.data() + 3 * ctx.record);
    if (normals) std::copy(v + 3, v + 6, mesh.normals.data() + 3 * ctx.record);
    if (values) mesh.values[ctx.record] = v[6];
  }
}

// Polygons become fans (v0, vk, vk+1); a face with fewer than 3 corners is an error.
// `group_property` (when below the property count): the face's edge group, given to
// each triangle of its fan.
template <class Source>
void read_faces(Source& src, const Element& e, std::size_t index_property, std::size_t group_property,
                std::uint64_t vertex_count, Context& ctx, Mesh& mesh) {
  mesh.triangles.reserve(3 * e.count);
  std::vector<std::uint32_t> corners;
  for (ctx.record = 0; ctx.record < e.count; ++ctx.record) {
    const std::size_t before = mesh.triangles.size();
    std::uint8_t group = 0;
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (i == group_property) {
        const std::int64_t g = src.integer(p.type);
        if (g < 0 || g > 255) ctx.fail("edge group " + std::to_string(g) + " is not in 0..255");
        group = static_cast<std::uint8_t>(g);
        continue;
      }
      if (i != index_property) {
        skip_property(src, p, ctx);
        continue;
      }
      const std::uint64_t n = list_length(src, p, ctx);
      if (n < 3) ctx.fail("a face with " + std::to_string(n) + " vertices (at least 3)");
      corners.clear();
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::int64_t v = src.integer(p.type);
        if (v < 0 || static_cast<std::uint64_t>(v) >= vertex_count)
          ctx.fail("vertex index " + std::to_string(v) + " out of range (the file has " +
                   std::to_string(vertex_count) + " vertices)");
        corners.push_back(static_cast<std::uint32_t>(v));
      }
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
        mesh.triangles.push_back(corners[0]);
        mesh.triangles.push_back(corners[k]);
        mesh.triangles.push_back(corners[k + 1]);
      }
    }
    if (group_property < e.properties.size())
      mesh.face_groups.insert(mesh.face_groups.end(), (mesh.triangles.size() - before) / 3, group);
  }
}

// What read_body needs to know about the header's vertex and face elements.
struct Layout {
  const Element* vertex = nullptr;
  const Element* face = nullptr;  // may be absent: a point cloud
  bool normals = false;
  bool values = false;
  std::size_t face_indices = 0;  // index of the vertex_indices property of "face"
  std::size_t face_groups = SIZE_MAX;  // index of its edge_group property, if any
  std::uint64_t vertex_count = 0;
};

template <class Source>
void read_body(Source& src, const Header& h, const Layout& layout, Context& ctx, Mesh& mesh) {
  for (const Element& e : h.elements) {
    ctx.element = &e;
    if (e.properties.empty()) continue;  // records of no bytes
    if (&e == layout.vertex)
      read_vertices(src, e, layout.normals, layout.values, ctx, mesh);
    else if (&e == layout.face)
      read_faces(src, e, layout.face_indices, layout.face_groups, layout.vertex_count, ctx, mesh);
    else
      for (ctx.record = 0; ctx.record < e.count; ++ctx.record)
        for (const Property& p : e.properties) skip_property(src, p, ctx);
  }
}

const Element* find_element(const Header& h, const char* name) {
  for (const Element& e : h.elements)
    if (e.name == name) return &e;
  return nullptr;
}

bool has_scalar(const Element& e, const char* name) {
  return std::any_of(e.properties.begin(), e.properties.end(),
                     [&](const Property& p) { return !p.list && p.name == name; });
}

// Every record takes at least a few bytes; reject counts the file cannot hold before
// allocating for them (a corrupt count must not become a huge allocation).
void check_counts(const std::string& path, const Header& h, std::size_t body_size) {
  std::uint64_t needed = 0;
  for (const Element& e : h.elements) {
    std::uint64_t record = 0;
    for (const Property& p : e.properties)
      record += h.encoding == Encoding::Ascii ? 1 : type_size(p.list ? p.count_type : p.type);
    if (record == 0) continue;
    if (e.count > (body_size - std::min<std::uint64_t>(needed, body_size)) / record)
      throw_invalid(path, "file is shorter than its header declares (" + std::to_string(e.count) + " " +
                              e.name + " records; truncated?)");
    needed += e.count * record;
  }
}

Layout check_layout(const std::string& path, const Header& h) {
  Layout layout;
  const Element* vertex = find_element(h, "vertex");
  if (!vertex) throw_invalid(path, "no vertex element");
  if (!has_scalar(*vertex, "x") || !has_scalar(*vertex, "y") || !has_scalar(*vertex, "z"))
    throw_invalid(path, "vertex element lacks x, y or z");
  if (vertex->count > UINT32_MAX)
    throw Error(ErrorCode::Unsupported, path + ": " + std::to_string(vertex->count) +
                                            " vertices (at most 2^32 - 1 are supported)");
  layout.vertex = vertex;
  layout.vertex_count = vertex->count;
  layout.normals = has_scalar(*vertex, "nx") && has_scalar(*vertex, "ny") && has_scalar(*vertex, "nz");
  layout.values = has_scalar(*vertex, "value");
  if (const Element* face = find_element(h, "face")) {
    const auto& props = face->properties;
    const auto it = std::find_if(props.begin(), props.end(), [](const Property& p) {
      return p.list && (p.name == "vertex_indices" || p.name == "vertex_index");
    });
    if (it == props.end()) throw_invalid(path, "face element has no vertex_indices list");
    if (!is_integer(it->type)) throw_invalid(path, "face vertex_indices must have an integer type");
    layout.face = face;
    layout.face_indices = static_cast<std::size_t>(it - props.begin());
    const auto group = std::find_if(props.begin(), props.end(),
                                    [](const Property& p) { return !p.list && p.name == "edge_group"; });
    if (group != props.end() && is_integer(group->type)) layout.face_groups = static_cast<std::size_t>(group - props.begin());
  }
  return layout;
}

constexpr bool kHostBigEndian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;

}  // namespace

Mesh read_ply(const std::string& path, std::string_view bytes) {
  const Header h = parse_header(path, bytes);
  const std::string_view body = bytes.substr(h.body);
  check_counts(path, h, body.size());
  const Layout layout = check_layout(path, h);
  Context ctx{path};
  Mesh mesh;
  // Data after the last element means the header's counts do not describe the data.
  const auto check_end = [&](std::size_t left, const char* unit) {
    if (left > 0)
      throw_invalid(path, std::to_string(left) + " " + unit +
                              " after the last element: the header's counts do not match the data");
  };
  if (h.encoding == Encoding::Ascii) {
    AsciiSource src(body, ctx);
    read_body(src, h, layout, ctx, mesh);
    check_end(src.left(), "characters");
  } else {
    BinarySource src(body, (h.encoding == Encoding::BinaryBigEndian) != kHostBigEndian, ctx);
    read_body(src, h, layout, ctx, mesh);
    check_end(src.left(), "bytes");
  }
  return mesh;
}

}  // namespace eg::io
