// Wavefront OBJ: "v", "vn" and "f" lines. Floats are written shortest-round-trip, so
// reading a file back gives bit-identical positions.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <cstdint>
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

constexpr std::size_t kFloatChars = 16;  // longest shortest-round-trip float: "-1.17549435e-38"
constexpr std::size_t kIndexChars = 10;  // 4294967295

char* put_vector_line(char* out, const char* keyword, const float* v) {
  while (*keyword) *out++ = *keyword++;
  for (int k = 0; k < 3; ++k) {
    *out++ = ' ';
    out = std::to_chars(out, out + kFloatChars, v[k]).ptr;
  }
  *out++ = '\n';
  return out;
}

constexpr std::size_t kVectorLineChars = 4 + 3 * (kFloatChars + 1);
constexpr std::size_t kFaceLineChars = 3 + 3 * (2 * kIndexChars + 3);

}  // namespace

const std::string_view kObjHeader = "# written by edgegroups\n";

// Each "v" line is followed by its vertex's "vn" line, so that a streaming writer can
// write vertices as they come.
void write_obj_vertices(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout) {
  const float* p = piece.positions;
  const float* n = piece.normals;
  const std::size_t chars = (layout.normals ? 2 : 1) * kVectorLineChars;
  write_items(write, piece.vertex_count, chars, [&](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t i = begin; i != end; ++i) {
      out = put_vector_line(out, "v", p + 3 * i);
      if (layout.normals) out = put_vector_line(out, "vn", n + 3 * i);
    }
    return out;
  });
}

// With normals each corner names its vertex's normal: "f a//a b//b c//c".
void write_obj_faces(const WriteBytes& write, const MeshPiece& piece, RecordLayout layout) {
  const std::uint32_t* t = piece.triangles;
  write_items(write, piece.triangle_count, kFaceLineChars, [&](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t f = begin; f != end; ++f) {
      *out++ = 'f';
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t index = t[3 * f + k] + 1;  // OBJ counts from 1
        *out++ = ' ';
        out = std::to_chars(out, out + kIndexChars, index).ptr;
        if (layout.normals) {
          *out++ = '/';
          *out++ = '/';
          out = std::to_chars(out, out + kIndexChars, index).ptr;
        }
      }
      *out++ = '\n';
    }
    return out;
  });
}

void write_obj(AtomicFile& file, const Mesh& mesh) {
  const RecordLayout layout = layout_of(mesh);
  const MeshPiece piece = whole_piece(mesh);
  file.write(kObjHeader);
  write_obj_vertices(bytes_to(file), piece, layout);
  write_obj_faces(bytes_to(file), piece, layout);
}

// ---------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------
namespace {

// A cursor over one line of the file: numbers are parsed in place, and the line ends at
// its '\n' without being searched for first.
class Line {
 public:
  Line(const char* p, const char* end) : p_(p), end_(end) {}

  // Skips blanks; false at the end of the line or at a comment.
  bool more() {
    while (p_ != end_ && is_blank(*p_)) ++p_;
    return p_ != end_ && *p_ != '\n' && *p_ != '#';
  }
  // The word at the cursor (for keywords and error messages); does not move.
  std::string_view word() const {
    const char* q = p_;
    while (q != end_ && !is_blank(*q) && *q != '\n') ++q;
    return {p_, static_cast<std::size_t>(q - p_)};
  }
  void skip_word() { p_ += word().size(); }
  // A number at the cursor; on failure the cursor stays.
  template <class T>
  bool number(T& value) {
    const auto r = std::from_chars(p_, end_, value);
    if (r.ec != std::errc()) return false;
    p_ = r.ptr;
    return true;
  }
  bool take(char c) {
    if (p_ == end_ || *p_ != c) return false;
    ++p_;
    return true;
  }
  bool at_blank() const { return p_ == end_ || is_blank(*p_) || *p_ == '\n'; }
  // Where the next line starts (usually right here, after a fully parsed line).
  const char* next_line() const {
    const void* eol = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
    return eol ? static_cast<const char*>(eol) + 1 : end_;
  }

 private:
  static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }
  const char* p_;
  const char* end_;
};

class ObjReader {
 public:
  explicit ObjReader(const std::string& path) : path_(path) {}

  Mesh read(std::string_view bytes) {
    reserve(bytes);
    const char* end = bytes.data() + bytes.size();
    for (const char* p = bytes.data(); p < end;) {
      ++line_;
      Line line(p, end);
      read_line(line);
      p = line.next_line();
    }
    if (mesh_.vertex_count() > UINT32_MAX)
      throw Error(ErrorCode::Unsupported, path_ + ": more than 2^32 - 1 vertices");
    mesh_.normals = per_vertex_normals();
    return std::move(mesh_);
  }

 private:
  // Growing by doubling copies and first-touches twice the memory: reserve what samples
  // of the file suggest (reserved but unused memory costs nothing).
  void reserve(std::string_view bytes) {
    constexpr std::size_t kSamples = 16, kSampleBytes = std::size_t{1} << 16;
    std::size_t v = 0, vn = 0, f = 0, sampled = 0;
    for (std::size_t s = 0; s < kSamples; ++s) {
      const std::string_view window = bytes.substr(bytes.size() / kSamples * s, kSampleBytes);
      sampled += window.size();
      for (std::size_t i = window.find('\n'); i != std::string_view::npos; i = window.find('\n', i + 1)) {
        const std::string_view start = window.substr(i + 1, 3);
        v += start.substr(0, 2) == "v ";
        vn += start == "vn ";
        f += start.substr(0, 2) == "f ";
      }
    }
    const double scale = 1.1 * static_cast<double>(bytes.size()) / static_cast<double>(std::max<std::size_t>(sampled, 1));
    mesh_.positions.reserve(static_cast<std::size_t>(3 * v * scale));
    normals_.reserve(static_cast<std::size_t>(3 * vn * scale));
    mesh_.triangles.reserve(static_cast<std::size_t>(3 * f * scale));
    if (vn > 0) corner_normals_.reserve(static_cast<std::size_t>(3 * f * scale));
  }

  void read_line(Line& line) {
    if (!line.more()) return;
    const std::string_view keyword = line.word();
    line.skip_word();
    if (keyword == "v")
      read_vector(line, mesh_.positions, "vertex");
    else if (keyword == "vn")
      read_vector(line, normals_, "normal");
    else if (keyword == "f")
      read_face(line);
    else if (!is_obj_statement(keyword))  // not an OBJ file, or not one we understand
      fail("unknown statement '" + excerpt(keyword) + "' (not a Wavefront OBJ file?)");
    // The other statements (vt, g, o, s, usemtl, mtllib, l, curves...) carry no geometry we keep.
  }

  // Wavefront's statements (OBJ spec, Appendix B1), with or without geometry we keep.
  static bool is_obj_statement(std::string_view k) {
    static const char* const kStatements[] = {
        "v",     "vt",    "vn",   "vp",   "f",    "l",     "p",     "g",        "o",        "s",          "mg",
        "usemtl", "mtllib", "usemap", "maplib", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf",
        "parm",  "trim",  "hole", "scrv", "sp",   "end",   "con",   "bevel",    "c_interp", "d_interp",   "lod",
        "shadow_obj", "trace_obj", "ctech", "stech", "call", "csh", "fo"};
    for (const char* s : kStatements)
      if (k == s) return true;
    return false;
  }

  // Three coordinates; more (a "w" or vertex colours) are ignored.
  void read_vector(Line& line, Buffer<float>& out, const char* what) {
    for (int k = 0; k < 3; ++k) {
      if (!line.more()) fail(std::string(what) + " needs 3 coordinates");
      const std::string_view word = line.word();
      float value;  // parsed as float directly: no double rounding
      if (!line.number(value) || !line.at_blank()) fail("bad number '" + excerpt(word) + "'");
      out.push_back(value);
    }
  }

  // "v", "v/vt", "v/vt/vn" or "v//vn" per corner; polygons become fans.
  void read_face(Line& line) {
    corners_.clear();
    while (line.more()) {
      const std::string_view word = line.word();
      Corner c;
      std::int64_t v = 0, vt = 0, vn = 0;
      if (!line.number(v)) fail("bad vertex index '" + excerpt(word) + "'");
      c.vertex = static_cast<std::uint32_t>(resolve(v, mesh_.vertex_count(), "vertex", word));
      if (line.take('/')) {
        line.number(vt);  // texture coordinates are not kept
        if (line.take('/')) {
          if (!line.number(vn)) fail("bad normal index in '" + excerpt(word) + "'");
          c.normal = resolve(vn, normals_.size() / 3, "normal", word);
        }
      }
      if (!line.at_blank()) fail("bad face corner '" + excerpt(word) + "'");
      corners_.push_back(c);
    }
    if (corners_.size() < 3) fail("face needs at least 3 vertices");
    for (std::size_t k = 1; k + 1 < corners_.size(); ++k)
      for (const Corner& c : {corners_[0], corners_[k], corners_[k + 1]}) {
        mesh_.triangles.push_back(c.vertex);
        if (!all_corners_have_normals_) continue;
        if (c.normal < 0) {
          all_corners_have_normals_ = false;
          corner_normals_ = {};
        } else {
          corner_normals_.push_back(static_cast<std::uint32_t>(c.normal));
        }
      }
  }

  // 1-based, or negative: relative to the end of what is defined so far.
  std::int64_t resolve(std::int64_t i, std::size_t defined, const char* what, std::string_view word) const {
    if (i == 0) fail(std::string("bad ") + what + " index 0 in '" + excerpt(word) + "' (indices start at 1)");
    const std::int64_t index = i > 0 ? i - 1 : static_cast<std::int64_t>(defined) + i;
    if (index < 0 || index >= static_cast<std::int64_t>(defined))
      fail(std::string(what) + " index " + std::to_string(i) + " out of range (" + std::to_string(defined) +
           " defined so far)");
    return index;
  }

  // OBJ normals belong to face corners; a Mesh has one per vertex. We keep them when
  // every used vertex has one (the first corner's wins), as for files we wrote.
  Buffer<float> per_vertex_normals() const {
    Buffer<float> normals;
    if (normals_.empty() || !all_corners_have_normals_) return normals;
    constexpr std::uint32_t kNone = UINT32_MAX;
    std::vector<std::uint32_t> of_vertex(mesh_.vertex_count(), kNone);
    for (std::size_t i = 0; i < corner_normals_.size(); ++i) {
      std::uint32_t& n = of_vertex[mesh_.triangles[i]];
      if (n == kNone) n = corner_normals_[i];
    }
    normals.assign(mesh_.positions.size(), 0.0f);
    for (std::size_t v = 0; v < of_vertex.size(); ++v)
      if (of_vertex[v] != kNone)
        for (int k = 0; k < 3; ++k) normals[3 * v + k] = normals_[3 * std::size_t{of_vertex[v]} + k];
    return normals;
  }

  [[noreturn]] void fail(const std::string& problem) const {
    throw_invalid(path_, "line " + std::to_string(line_) + ": " + problem);
  }

  struct Corner {
    std::uint32_t vertex = 0;
    std::int64_t normal = -1;
  };

  const std::string& path_;
  std::size_t line_ = 0;
  Mesh mesh_;
  Buffer<float> normals_;
  bool all_corners_have_normals_ = true;
  std::vector<std::uint32_t> corner_normals_;  // per triangle corner, while all have one
  std::vector<Corner> corners_;
};

}  // namespace

Mesh read_obj(const std::string& path, std::string_view bytes) { return ObjReader(path).read(bytes); }

}  // namespace eg::io
