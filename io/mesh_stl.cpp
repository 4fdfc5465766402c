// STL: we write binary; we read binary and ascii. STL stores three positions per facet
// and no connectivity, so the reader welds corners with exactly equal positions.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "edgegroups/edgegroups.h"
#include "engine/topology.h"
#include "io/mesh_formats.h"
#include "io/text_excerpt.h"

namespace eg::io {

namespace {
constexpr std::size_t kHeaderBytes = 80;
}  // namespace

// ---------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------
std::string stl_header(std::uint64_t triangles, const std::string& path) {
  if (triangles > UINT32_MAX)
    throw Error(ErrorCode::Unsupported, "cannot write " + path + ": binary STL holds at most 2^32 - 1 triangles");
  char header[kHeaderBytes + 4] = "binary STL written by edgegroups";
  put_le32(header + kHeaderBytes, static_cast<std::uint32_t>(triangles));
  return std::string(header, sizeof header);
}

void write_stl_facets(const WriteBytes& write, const MeshPiece& piece, const float* positions) {
  const float* p = positions;
  const std::uint32_t* t = piece.triangles;
  write_items(write, piece.triangle_count, kStlFacetBytes, [&](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t f = begin; f != end; ++f) {
      const float* c[3] = {p + 3 * t[3 * f], p + 3 * t[3 * f + 1], p + 3 * t[3 * f + 2]};
      // The facet normal from the winding (readers mostly ignore it, some check it).
      const double u[3] = {double(c[1][0]) - c[0][0], double(c[1][1]) - c[0][1], double(c[1][2]) - c[0][2]};
      const double v[3] = {double(c[2][0]) - c[0][0], double(c[2][1]) - c[0][1], double(c[2][2]) - c[0][2]};
      double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (double& x : n) x = len > 0 ? x / len : 0.0;
      for (double x : n) out = put_le32(out, static_cast<float>(x));
      for (const float* corner : c)
        for (int k = 0; k < 3; ++k) out = put_le32(out, corner[k]);
      *out++ = 0;  // attribute byte count
      *out++ = 0;
    }
    return out;
  });
}

void write_stl(AtomicFile& file, const Mesh& mesh) {
  file.write(stl_header(mesh.triangle_count(), file.path()));
  write_stl_facets(bytes_to(file), whole_piece(mesh), mesh.positions.data());
}

// ---------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------
namespace {

// Merges corners (x, y, z per corner, 3 corners per facet) with exactly equal positions
// (0 and -0 count as equal). Vertices are numbered by first appearance.
Mesh weld(const Buffer<float>& corners) {
  const std::size_t n = corners.size() / 3;
  Mesh mesh;
  // triangles[c] first holds the first corner at c's position, then c's vertex number:
  // first[c] <= c, so first[c]'s number is already known when c is reached.
  mesh.triangles = first_at_same_position(corners.data(), n);
  std::uint32_t* t = mesh.triangles.data();
  const std::size_t vertices = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t count) {
        for (std::size_t c = r.begin(); c != r.end(); ++c) count += t[c] == c;
        return count;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
  mesh.positions.resize(3 * vertices);
  std::uint32_t next = 0;
  for (std::size_t c = 0; c < n; ++c) {
    if (t[c] == c) {
      std::copy(corners.begin() + 3 * c, corners.begin() + 3 * c + 3, mesh.positions.begin() + 3 * next);
      t[c] = next++;
    } else {
      t[c] = t[t[c]];
    }
  }
  return mesh;
}

Buffer<float> read_binary_corners(std::string_view bytes, std::uint32_t count) {
  Buffer<float> corners(std::size_t{9} * count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f != r.end(); ++f) {
      const char* facet = bytes.data() + kHeaderBytes + 4 + kStlFacetBytes * f + 12;  // skip the stored normal
      for (int k = 0; k < 9; ++k) {
        const std::uint32_t v = get_le32(facet + 4 * k);
        std::memcpy(&corners[9 * f + k], &v, 4);
      }
    }
  });
  return corners;
}

// "solid NAME  facet normal n n n  outer loop  vertex x y z (3 times)  endloop  endfacet
// ...  endsolid NAME", one solid or several, the keywords in exactly that order (names
// run to the end of their line).
Buffer<float> read_ascii_corners(const std::string& path, std::string_view text) {
  std::size_t pos = 0, line = 1;
  std::string_view w;
  auto next = [&] {
    for (; pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos])); ++pos)
      if (text[pos] == '\n') ++line;
    if (pos == text.size()) return false;
    const std::size_t start = pos;
    while (pos < text.size() && !std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    w = text.substr(start, pos - start);
    return true;
  };
  auto skip_line = [&] {
    while (pos < text.size() && text[pos] != '\n') ++pos;
  };
  auto fail = [&](const std::string& problem) { throw_invalid(path, "line " + std::to_string(line) + ": " + problem); };
  auto expect = [&](const char* keyword) {
    if (!next()) fail(std::string("the file ends where '") + keyword + "' belongs (truncated?)");
    if (w != keyword) fail(std::string("expected '") + keyword + "', got '" + excerpt(w) + "'");
  };
  auto number = [&] {
    float v;
    if (!next()) fail("the file ends inside a facet (truncated?)");
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size()) fail("bad number '" + excerpt(w) + "'");
    return v;
  };

  Buffer<float> corners;
  while (next()) {
    if (w != "solid") fail("expected 'solid', got '" + excerpt(w) + "'");
    skip_line();  // its name
    for (;;) {
      if (!next()) fail("the file ends inside a solid (truncated?)");
      if (w == "endsolid") break;
      if (w != "facet") fail("expected 'facet' or 'endsolid', got '" + excerpt(w) + "'");
      expect("normal");
      for (int k = 0; k < 3; ++k) (void)number();
      expect("outer");
      expect("loop");
      for (int c = 0; c < 3; ++c) {
        expect("vertex");
        for (int k = 0; k < 3; ++k) corners.push_back(number());
      }
      expect("endloop");
      expect("endfacet");
    }
    skip_line();  // its name
  }
  return corners;
}

}  // namespace

Mesh read_stl(const std::string& path, std::string_view bytes) {
  // Binary files may also start with "solid"; their exact size gives them away.
  const bool has_count = bytes.size() >= kHeaderBytes + 4;
  const std::uint32_t declared = has_count ? get_le32(bytes.data() + kHeaderBytes) : 0;
  const std::uint64_t binary_size = kHeaderBytes + 4 + std::uint64_t{kStlFacetBytes} * declared;
  const bool binary = has_count && bytes.size() == binary_size;
  if (!binary && bytes.substr(0, 5) == "solid") return weld(read_ascii_corners(path, bytes));
  if (!has_count) throw_invalid(path, "too short for a binary STL (" + std::to_string(bytes.size()) + " bytes)");
  if (bytes.size() < binary_size)
    throw_invalid(path, "truncated binary STL: " + std::to_string(declared) + " facets need " + std::to_string(binary_size) +
                            " bytes, the file has " + std::to_string(bytes.size()));
  if (bytes.size() > binary_size)
    throw_invalid(path, "binary STL declares " + std::to_string(declared) + " facets (" + std::to_string(binary_size) +
                            " bytes) but the file has " + std::to_string(bytes.size()) + " bytes");
  return weld(read_binary_corners(bytes, declared));
}

}  // namespace eg::io
