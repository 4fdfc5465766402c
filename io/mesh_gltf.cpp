// Binary glTF 2.0 (.glb): one scene, one node, one mesh, positions in world units.
//
// Plain buffers (MeshWriteOptions::draco false): one interleaved vertex buffer view
// (POSITION, then NORMAL and _VALUE when the mesh has them: 12, 24, 16 or 28 bytes per
// vertex) and 32-bit indices. Without face groups the mesh is one primitive; with them,
// one primitive per group present (ascending), all over the same vertex accessors, so
// the mesh stays welded while every viewer can show (and colour, by material) the
// groups; each such primitive has "extras": {"edge_group": g}.
//
// Draco (the default): one primitive with KHR_draco_mesh_compression, the bytes of
// io/mesh_draco.h (Edgebreaker, positions at draco_bits, normals at 10 bits, values
// lossless). Draco compresses each primitive on its own, so face groups would split the
// mesh at every group border: the writer refuses them (mesh_format_carries says so).
// A mesh without triangles is written with plain buffers as points.
//
// Streaming (mesh_file_sink, plain only): vertex records and each group's indices go to
// scratch files as pieces arrive, and at finish() the header and the JSON (whose counts
// and bounds are known only then) are written and the scratch files appended (an
// in-kernel copy). The file equals, byte for byte, write_mesh of the assembled mesh.
// Draco files collect the mesh and encode it at finish().
//
// Reading: triangle (and point) primitives of every mesh, plain or Draco-compressed;
// primitives sharing one POSITION accessor share their vertices (one welded mesh, as we
// write face groups); "extras.edge_group" on every primitive gives the face groups.
// Node transforms are not applied.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "edgegroups/edgegroups.h"
#include "io/atomic_file.h"
#include "io/mesh_draco.h"
#include "io/mesh_formats.h"
#include "io/mesh_sink.h"

namespace eg::io {

namespace {

using nlohmann::json;

constexpr std::uint32_t kMagic = 0x46546C67;      // "glTF"
constexpr std::uint32_t kJsonChunk = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kBinChunk = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126, kUnsignedInt = 5125, kUnsignedShort = 5123, kUnsignedByte = 5121;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr const char* kDraco = "KHR_draco_mesh_compression";
constexpr const char* kValueAttribute = "_VALUE";

// ---- writing ------------------------------------------------------------------------------

// Per group, in order: (group, or -1 for a mesh without face groups; triangle count).
using GroupCounts = std::vector<std::pair<int, std::uint64_t>>;

// What the JSON of a plain file says: counts, layout and the positions' bounds.
struct PlainSummary {
  std::uint64_t vertices = 0;
  RecordLayout layout;
  std::array<float, 3> lo{}, hi{};
  GroupCounts groups;
};


void grow_bounds(const float* p, std::size_t n, bool& any, std::array<float, 3>& lo, std::array<float, 3>& hi) {
  for (std::size_t v = 0; v < n; ++v)
    for (int k = 0; k < 3; ++k) {
      const float x = p[3 * v + k];
      lo[k] = any ? std::min(lo[k], x) : x;
      hi[k] = any ? std::max(hi[k], x) : x;
      if (k == 2) any = true;
    }
}

json vec3(const std::array<float, 3>& v) { return json::array({double(v[0]), double(v[1]), double(v[2])}); }

// A distinct colour per group (a ten-colour qualitative palette, repeated past ten).
json group_colour(int group) {
  static const float kPalette[10][3] = {{0.12f, 0.47f, 0.71f}, {1.00f, 0.50f, 0.05f}, {0.17f, 0.63f, 0.17f},
                                        {0.84f, 0.15f, 0.16f}, {0.58f, 0.40f, 0.74f}, {0.55f, 0.34f, 0.29f},
                                        {0.89f, 0.47f, 0.76f}, {0.50f, 0.50f, 0.50f}, {0.74f, 0.74f, 0.13f},
                                        {0.09f, 0.75f, 0.81f}};
  const float* c = group < 0 ? nullptr : kPalette[group % 10];
  return c ? json::array({c[0], c[1], c[2], 1.0}) : json::array({0.8, 0.8, 0.8, 1.0});
}

json material(int group) {
  json m = {{"name", group < 0 ? std::string("isosurface") : "edge group " + std::to_string(group)},
            {"pbrMetallicRoughness", {{"baseColorFactor", group_colour(group)}, {"metallicFactor", 0.0},
                                      {"roughnessFactor", 0.6}}},
            {"doubleSided", true}};  // isosurfaces face toward decreasing values: inward for some fields
  return m;
}

// The document around the mesh's primitives and accessors.
json document(json primitives, json accessors, json buffer_views, json materials, std::uint64_t bin_bytes,
              bool draco) {
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "edgegroups"}}}};
  if (primitives.empty()) return doc;  // an empty mesh: no scene content
  doc["scene"] = 0;
  doc["scenes"] = json::array({{{"nodes", json::array({0})}}});
  doc["nodes"] = json::array({{{"mesh", 0}, {"name", "isosurface"}}});
  doc["meshes"] = json::array({{{"name", "isosurface"}, {"primitives", std::move(primitives)}}});
  doc["materials"] = std::move(materials);
  doc["accessors"] = std::move(accessors);
  doc["bufferViews"] = std::move(buffer_views);
  doc["buffers"] = json::array({{{"byteLength", bin_bytes}}});
  if (draco) doc["extensionsUsed"] = doc["extensionsRequired"] = json::array({kDraco});
  return doc;
}

std::uint64_t padded4(std::uint64_t n) { return (n + 3) & ~std::uint64_t(3); }

// The 12-byte header, the JSON chunk and the BIN chunk's 8-byte header (bin_bytes of data
// follow, a multiple of 4; none when 0).
std::string glb_head(const json& doc, std::uint64_t bin_bytes, const std::string& path) {
  std::string text = doc.dump();
  text.resize(padded4(text.size()), ' ');
  const std::uint64_t total = 12 + 8 + text.size() + (bin_bytes > 0 ? 8 + bin_bytes : 0);
  if (total > UINT32_MAX) throw Error(ErrorCode::Unsupported, "cannot write " + path + ": a .glb file holds at most 4 GiB");
  std::string head(12 + 8, '\0');
  char* p = head.data();
  p = put_le32(p, kMagic);
  p = put_le32(p, std::uint32_t(2));
  p = put_le32(p, std::uint32_t(total));
  p = put_le32(p, std::uint32_t(text.size()));
  put_le32(p, kJsonChunk);
  head += text;
  if (bin_bytes > 0) {
    char chunk[8];
    put_le32(put_le32(chunk, std::uint32_t(bin_bytes)), kBinChunk);
    head.append(chunk, 8);
  }
  return head;
}

std::string plain_head(const PlainSummary& s, const std::string& path) {
  const std::uint64_t stride = vertex_record_bytes(s.layout);
  const std::uint64_t vertex_view = s.vertices * stride;
  json accessors = json::array(), views = json::array(), primitives = json::array(), materials = json::array();
  if (s.vertices > 0) {
    views.push_back({{"buffer", 0}, {"byteOffset", 0}, {"byteLength", vertex_view}, {"byteStride", stride},
                     {"target", kArrayBuffer}});
    accessors.push_back({{"bufferView", 0}, {"byteOffset", 0}, {"componentType", kFloat}, {"count", s.vertices},
                         {"type", "VEC3"}, {"min", vec3(s.lo)}, {"max", vec3(s.hi)}});
  }
  json attributes = {{"POSITION", 0}};
  std::uint64_t offset = 12;
  if (s.layout.normals) {
    attributes["NORMAL"] = accessors.size();
    accessors.push_back({{"bufferView", 0}, {"byteOffset", offset}, {"componentType", kFloat}, {"count", s.vertices},
                         {"type", "VEC3"}});
    offset += 12;
  }
  if (s.layout.values) {
    attributes[kValueAttribute] = accessors.size();
    accessors.push_back({{"bufferView", 0}, {"byteOffset", offset}, {"componentType", kFloat}, {"count", s.vertices},
                         {"type", "SCALAR"}});
  }
  std::uint64_t bin = vertex_view;
  for (const auto& [group, triangles] : s.groups) {
    json primitive = {{"attributes", attributes}, {"mode", 4}, {"material", materials.size()}};
    primitive["indices"] = accessors.size();
    accessors.push_back(
        {{"bufferView", views.size()}, {"componentType", kUnsignedInt}, {"count", 3 * triangles}, {"type", "SCALAR"}});
    views.push_back({{"buffer", 0}, {"byteOffset", bin}, {"byteLength", 12 * triangles}, {"target", kElementArrayBuffer}});
    bin += 12 * triangles;
    if (group >= 0) primitive["extras"] = {{"edge_group", group}};
    primitives.push_back(std::move(primitive));
    materials.push_back(material(group));
  }
  if (s.groups.empty() && s.vertices > 0) {  // points
    primitives.push_back({{"attributes", attributes}, {"mode", 0}, {"material", 0}});
    materials.push_back(material(-1));
  }
  return glb_head(document(primitives, accessors, views, materials, bin, false), bin, path);
}

// Formatters shared by the whole-mesh writer and the streaming sink (the vertex records
// are PLY's, write_vertex_records). The indices of the piece's triangles in `group` (-1: all).
void write_glb_indices(const WriteBytes& write, const MeshPiece& piece, int group) {
  const std::uint32_t* t = piece.triangles;
  const std::uint8_t* g = piece.face_groups;
  write_items(write, piece.triangle_count, 12, [&](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t f = begin; f != end; ++f)
      if (group < 0 || g[f] == group)
        for (int k = 0; k < 3; ++k) out = put_le32(out, t[3 * f + k]);
    return out;
  });
}

GroupCounts group_counts(const std::uint8_t* groups, std::size_t triangles, bool with_groups) {
  if (!with_groups) return triangles ? GroupCounts{{-1, triangles}} : GroupCounts{};
  std::array<std::uint64_t, 256> n{};
  for (std::size_t f = 0; f < triangles; ++f) ++n[groups[f]];
  GroupCounts out;
  for (int g = 0; g < 256; ++g)
    if (n[std::size_t(g)]) out.emplace_back(g, n[std::size_t(g)]);
  return out;
}

[[noreturn]] void refuse_draco_groups(const std::string& path) {
  throw Error(ErrorCode::InvalidArgument,
              "cannot write " + path +
                  ": face groups in a .glb need plain buffers (--no-draco; Draco would split the mesh at every group border)");
}

void check_gltf_request(const Mesh& mesh, const MeshWriteOptions& options, const std::string& path) {
  if (options.draco) check_draco_options(options, path);
  if (options.draco && layout_of(mesh).face_groups && mesh.triangle_count() > 0) refuse_draco_groups(path);
}

void write_draco_glb(AtomicFile& file, const Mesh& mesh, const MeshWriteOptions& options) {
  const RecordLayout layout = layout_of(mesh);
  const DracoBytes encoded = encode_draco(mesh, options, false, file.path());
  bool any = false;
  std::array<float, 3> lo{}, hi{};
  grow_bounds(mesh.positions.data(), mesh.vertex_count(), any, lo, hi);
  json accessors = json::array();
  json attributes = {{"POSITION", 0}}, compressed = {{"POSITION", encoded.position_id}};
  accessors.push_back({{"componentType", kFloat}, {"count", encoded.points}, {"type", "VEC3"}, {"min", vec3(lo)},
                       {"max", vec3(hi)}});
  if (layout.normals) {
    attributes["NORMAL"] = accessors.size();
    compressed["NORMAL"] = encoded.normal_id;
    accessors.push_back({{"componentType", kFloat}, {"count", encoded.points}, {"type", "VEC3"}});
  }
  if (layout.values) {
    attributes[kValueAttribute] = accessors.size();
    compressed[kValueAttribute] = encoded.value_id;
    accessors.push_back({{"componentType", kFloat}, {"count", encoded.points}, {"type", "SCALAR"}});
  }
  json primitive = {{"attributes", attributes}, {"mode", 4}, {"material", 0}, {"indices", accessors.size()},
                    {"extensions", {{kDraco, {{"bufferView", 0}, {"attributes", compressed}}}}}};
  accessors.push_back({{"componentType", kUnsignedInt}, {"count", 3 * encoded.faces}, {"type", "SCALAR"}});
  const std::uint64_t bin = padded4(encoded.bytes.size());
  const json views = json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", encoded.bytes.size()}}});
  file.write(glb_head(document(json::array({primitive}), accessors, views, json::array({material(-1)}), bin, true), bin,
                      file.path()));
  file.write(encoded.bytes);
  file.write(std::string(bin - encoded.bytes.size(), '\0'));
}

}  // namespace

void write_glb(AtomicFile& file, const Mesh& mesh, const MeshWriteOptions& options) {
  check_gltf_request(mesh, options, file.path());
  if (options.draco && mesh.triangle_count() > 0) return write_draco_glb(file, mesh, options);
  const RecordLayout layout = layout_of(mesh);
  const MeshPiece piece = whole_piece(mesh);
  PlainSummary s;
  s.vertices = mesh.vertex_count();
  s.layout = layout;
  bool any = false;
  grow_bounds(mesh.positions.data(), mesh.vertex_count(), any, s.lo, s.hi);
  s.groups = group_counts(piece.face_groups, mesh.triangle_count(), layout.face_groups);
  file.write(plain_head(s, file.path()));
  write_vertex_records(bytes_to(file), piece, layout);
  for (const auto& group : s.groups) write_glb_indices(bytes_to(file), piece, group.first);
}

namespace {

// The streaming plain .glb sink (see the top of the file).
class GlbSink final : public MeshSink {
 public:
  explicit GlbSink(const std::string& path) : file_(path), tally_("cannot write " + path), vertices_(path) {}

  void append(const MeshPiece& piece) override {
    const RecordLayout layout = tally_.check(piece);
    write_vertex_records(bytes_to(vertices_), piece, layout);
    grow_bounds(piece.positions, piece.vertex_count, any_, lo_, hi_);
    const GroupCounts counts = group_counts(piece.face_groups, piece.triangle_count, layout.face_groups);
    for (const auto& [group, triangles] : counts) {
      Indices& run = groups_[group];
      if (!run.file) run.file = std::make_unique<ScratchFile>(file_.path());
      write_glb_indices(bytes_to(*run.file), piece, group);
      run.triangles += triangles;
    }
  }
  void finish() override {
    tally_.finish();
    PlainSummary s;
    s.vertices = tally_.vertices();
    s.layout = tally_.layout();
    s.lo = lo_;
    s.hi = hi_;
    for (const auto& [group, run] : groups_) s.groups.emplace_back(group, run.triangles);
    file_.write(plain_head(s, file_.path()));
    file_.append(vertices_);
    for (const auto& entry : groups_) file_.append(*entry.second.file);
    file_.commit();
  }

 private:
  struct Indices {
    std::unique_ptr<ScratchFile> file;
    std::uint64_t triangles = 0;
  };
  AtomicFile file_;
  PieceTally tally_;
  ScratchFile vertices_;
  std::map<int, Indices> groups_;  // by group, ascending (-1: no face groups)
  bool any_ = false;
  std::array<float, 3> lo_{}, hi_{};
};

// Draco: the whole mesh is encoded at once.
class DracoGlbSink final : public MeshSink {
 public:
  DracoGlbSink(const std::string& path, const MeshWriteOptions& options)
      : options_((check_draco_options(options, path), options)), file_(path),
        collect_(mesh_memory_sink(mesh_)), path_(path) {}

  void append(const MeshPiece& piece) override {
    if (piece.face_groups && piece.triangle_count > 0) refuse_draco_groups(path_);
    collect_->append(piece);
  }
  void finish() override {
    collect_->finish();
    write_glb(file_, mesh_, options_);
    file_.commit();
  }

 private:
  MeshWriteOptions options_;
  AtomicFile file_;
  Mesh mesh_;
  std::unique_ptr<MeshSink> collect_;
  std::string path_;
};

}  // namespace

std::unique_ptr<MeshSink> glb_file_sink(const std::string& path, const MeshWriteOptions& options) {
  if (options.draco) return std::make_unique<DracoGlbSink>(path, options);
  return std::make_unique<GlbSink>(path);
}

// ---- reading ------------------------------------------------------------------------------
namespace {

struct Reader {
  const std::string& path;
  json doc;
  std::string_view bin;  // the BIN chunk (buffer 0)

  [[noreturn]] void bad(const std::string& problem) const { throw_invalid(path, problem); }

  const json& at(const json& array_owner, const char* key, std::size_t index) const {
    const auto it = array_owner.find(key);
    if (it == array_owner.end() || !it->is_array() || index >= it->size())
      bad(std::string("reference to ") + key + "[" + std::to_string(index) + "], which does not exist");
    return (*it)[index];
  }
  std::uint64_t number(const json& object, const char* key, std::uint64_t fallback, bool required = false) const {
    const auto it = object.find(key);
    if (it == object.end()) {
      if (required) bad(std::string("missing '") + key + "'");
      return fallback;
    }
    if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<std::int64_t>() >= 0))
      bad(std::string("'") + key + "' must be a non-negative integer");
    return it->get<std::uint64_t>();
  }

  // The bytes of buffer view `index`.
  std::string_view view(std::size_t index) const {
    const json& v = at(doc, "bufferViews", index);
    if (number(v, "buffer", 0, true) != 0) throw Error(ErrorCode::Unsupported, path + ": buffers other than the GLB's own");
    const std::uint64_t offset = number(v, "byteOffset", 0), length = number(v, "byteLength", 0, true);
    if (offset > bin.size() || length > bin.size() - offset)
      bad("buffer view " + std::to_string(index) + " lies outside the binary chunk");
    return bin.substr(offset, length);
  }

  // Accessor `index` as `count` values of `components` components, converted to T.
  template <class T>
  std::vector<T> read(std::size_t index, int components, bool indices) const {
    const json& a = at(doc, "accessors", index);
    if (a.contains("sparse")) throw Error(ErrorCode::Unsupported, path + ": sparse accessors");
    const std::uint64_t count = number(a, "count", 0, true);
    const int type = int(number(a, "componentType", 0, true));
    const std::string shape = a.value("type", "");
    const std::string expected = components == 1 ? "SCALAR" : "VEC" + std::to_string(components);
    if (shape != expected) bad("accessor " + std::to_string(index) + " is " + shape + ", expected " + expected);
    const bool ok = indices ? (type == kUnsignedByte || type == kUnsignedShort || type == kUnsignedInt) : type == kFloat;
    if (!ok) throw Error(ErrorCode::Unsupported, path + ": accessor " + std::to_string(index) + " has component type " +
                                                     std::to_string(type));
    const std::size_t size = type == kUnsignedByte ? 1 : type == kUnsignedShort ? 2 : 4;
    const std::size_t element = size * std::size_t(components);
    std::vector<T> out;
    if (!a.contains("bufferView")) bad("accessor " + std::to_string(index) + " has no buffer view");
    const std::size_t view_index = number(a, "bufferView", 0);
    const std::string_view bytes = view(view_index);
    const std::uint64_t stride = number(at(doc, "bufferViews", view_index), "byteStride", element);
    const std::uint64_t offset = number(a, "byteOffset", 0);
    if (count > 0 && (stride < element || offset > bytes.size() || (count - 1) > (bytes.size() - offset) / stride ||
                      offset + (count - 1) * stride + element > bytes.size()))
      bad("accessor " + std::to_string(index) + " reads past its buffer view");
    out.resize(count * std::size_t(components));
    for (std::uint64_t i = 0; i < count; ++i) {
      const char* p = bytes.data() + offset + i * stride;
      for (int c = 0; c < components; ++c, p += size) {
        T& value = out[i * std::size_t(components) + std::size_t(c)];
        if (size == 1) value = T(static_cast<unsigned char>(*p));
        else if (size == 2) value = T(std::uint16_t(static_cast<unsigned char>(p[0]) | static_cast<unsigned char>(p[1]) << 8));
        else if (type == kFloat) {
          float f;
          const std::uint32_t u = get_le32(p);
          std::memcpy(&f, &u, 4);
          value = T(f);
        } else value = T(get_le32(p));
      }
    }
    return out;
  }
};

// One primitive's vertices and triangles (ids local to its vertex set).
struct Part {
  long long position = -1;  // the POSITION accessor (-1: Draco)
  Mesh mesh;
  int group = -1;
};

Part read_primitive(const Reader& r, const json& primitive) {
  Part part;
  const json& attributes = primitive.at("attributes");
  const int mode = int(r.number(primitive, "mode", 4));
  if (mode != 4 && mode != 0) throw Error(ErrorCode::Unsupported, r.path + ": primitives of mode " + std::to_string(mode));
  if (const auto extras = primitive.find("extras"); extras != primitive.end() && extras->is_object()) {
    const auto g = extras->find("edge_group");
    if (g != extras->end() && g->is_number_integer() && g->get<int>() >= 0 && g->get<int>() <= 255) part.group = g->get<int>();
  }
  const auto extensions = primitive.find("extensions");
  if (extensions != primitive.end() && extensions->contains(kDraco)) {
    const json& d = (*extensions)[kDraco];
    const json& ids = d.at("attributes");
    auto id = [&](const char* name) { return ids.contains(name) ? int(ids[name].get<int>()) : -1; };
    if (id("POSITION") < 0) r.bad("Draco primitive without POSITION");
    part.mesh = decode_draco(r.path, r.view(std::size_t(r.number(d, "bufferView", 0, true))), id("POSITION"),
                             id("NORMAL"), id(kValueAttribute));
    if (!attributes.contains("NORMAL")) part.mesh.normals = {};
    if (mode == 0) part.mesh.triangles = {};
    part.mesh.face_groups = {};
    return part;
  }
  if (!attributes.contains("POSITION")) r.bad("primitive without POSITION");
  part.position = attributes["POSITION"].get<long long>();
  const std::vector<float> p = r.read<float>(std::size_t(part.position), 3, false);
  part.mesh.positions.assign(p.begin(), p.end());
  const std::size_t n = p.size() / 3;
  if (attributes.contains("NORMAL")) {
    const std::vector<float> v = r.read<float>(attributes["NORMAL"].get<std::size_t>(), 3, false);
    if (v.size() == 3 * n) part.mesh.normals.assign(v.begin(), v.end());
  }
  if (attributes.contains(kValueAttribute)) {
    const std::vector<float> v = r.read<float>(attributes[kValueAttribute].get<std::size_t>(), 1, false);
    if (v.size() == n) part.mesh.values.assign(v.begin(), v.end());
  }
  if (mode == 0) return part;
  std::vector<std::uint32_t> t;
  if (primitive.contains("indices")) {
    t = r.read<std::uint32_t>(primitive["indices"].get<std::size_t>(), 1, true);
  } else {
    t.resize(n - n % 3);
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = std::uint32_t(i);
  }
  if (t.size() % 3 != 0) r.bad("a triangle primitive's index count is not a multiple of 3");
  for (std::uint32_t i : t)
    if (i >= n) r.bad("index " + std::to_string(i) + " out of range (" + std::to_string(n) + " vertices)");
  part.mesh.triangles.assign(t.begin(), t.end());
  return part;
}

}  // namespace

Mesh read_glb(const std::string& path, std::string_view bytes) {
  if (bytes.size() < 12 || get_le32(bytes.data()) != kMagic) throw_invalid(path, "not a binary glTF file (no 'glTF' magic)");
  if (get_le32(bytes.data() + 4) != 2)
    throw Error(ErrorCode::Unsupported, path + ": glTF container version " + std::to_string(get_le32(bytes.data() + 4)));
  const std::uint64_t total = get_le32(bytes.data() + 8);
  if (total > bytes.size()) throw_invalid(path, "file is shorter than its header declares (truncated?)");
  Reader r{path, {}, {}};
  std::size_t at = 12;
  bool have_json = false;
  while (at + 8 <= total) {
    const std::uint64_t length = get_le32(bytes.data() + at), type = get_le32(bytes.data() + at + 4);
    if (length > total - at - 8) throw_invalid(path, "chunk at byte " + std::to_string(at) + " runs past the end");
    const std::string_view data = bytes.substr(at + 8, length);
    if (!have_json) {
      if (type != kJsonChunk) throw_invalid(path, "the first chunk is not JSON");
      r.doc = json::parse(data.begin(), data.end(), nullptr, false);
      if (r.doc.is_discarded() || !r.doc.is_object()) throw_invalid(path, "the JSON chunk is not a JSON object");
      have_json = true;
    } else if (type == kBinChunk && r.bin.data() == nullptr) {
      r.bin = data;
    }
    at += 8 + std::size_t(padded4(length));
  }
  if (!have_json) throw_invalid(path, "no JSON chunk");

  Mesh mesh;
  try {
    std::map<long long, std::uint32_t> shared;  // POSITION accessor -> first vertex id
    bool normals = true, values = true, groups = true;
    std::vector<Part> parts;
    if (r.doc.contains("meshes"))
      for (const json& m : r.doc["meshes"])
        for (const json& primitive : m.at("primitives")) parts.push_back(read_primitive(r, primitive));
    for (const Part& p : parts) {
      normals = normals && !p.mesh.normals.empty();
      values = values && !p.mesh.values.empty();
      groups = groups && p.group >= 0 && !p.mesh.triangles.empty();
    }
    for (Part& p : parts) {
      std::uint32_t base = std::uint32_t(mesh.vertex_count());
      const auto it = p.position >= 0 ? shared.find(p.position) : shared.end();
      if (it != shared.end()) {
        base = it->second;
      } else {
        if (mesh.vertex_count() + p.mesh.vertex_count() > UINT32_MAX)
          throw Error(ErrorCode::Unsupported, path + ": more than 2^32 - 1 vertices");
        if (p.position >= 0) shared.emplace(p.position, base);
        mesh.positions.insert(mesh.positions.end(), p.mesh.positions.begin(), p.mesh.positions.end());
        if (normals) mesh.normals.insert(mesh.normals.end(), p.mesh.normals.begin(), p.mesh.normals.end());
        if (values) mesh.values.insert(mesh.values.end(), p.mesh.values.begin(), p.mesh.values.end());
      }
      for (std::uint32_t i : p.mesh.triangles) mesh.triangles.push_back(base + i);
      if (groups) mesh.face_groups.insert(mesh.face_groups.end(), p.mesh.triangle_count(), std::uint8_t(p.group));
    }
  } catch (const json::exception& e) {
    throw_invalid(path, std::string("malformed glTF JSON: ") + e.what());
  }
  return mesh;
}

}  // namespace eg::io
