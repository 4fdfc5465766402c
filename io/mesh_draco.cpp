// Draco (.drc): Google's compressed mesh format, through the Draco library.
//
// Writing: positions quantized to MeshWriteOptions::draco_bits, but to no more bits than
// the mesh's float coordinates resolve (position_bits: at most 25 whatever the mesh;
// Draco's encoder takes memory and time growing as 2^bits, 2 GB and 23 s at 30 bits for
// any mesh, while bits past float precision change nothing), normals to 10 bits
// (octahedral), values as a lossless float generic attribute named "value" in its
// metadata. Edgebreaker connectivity coding: on the paper's meshes it is about half
// the size of sequential coding at the same bits (bench/results/draco.md), and vertex
// and triangle order carry no meaning for a welded isosurface. It renumbers vertices and
// triangles; the geometry is the same up to quantization.
//
// Face groups are per triangle, and a Draco attribute is per point: a per-face attribute
// would split every vertex where groups meet, so every Draco reader (draco_decoder, a
// glTF viewer) would see an unwelded mesh. They go into the geometry metadata instead
// ("edge_group_zlib": one byte per face in the decoder's face order, zlib-compressed),
// which other readers ignore. The decoder's face order is found with a probe: the same
// connectivity encoded with each vertex's index as its (lossless) position, and decoded.
// Edgebreaker's traversal depends on the connectivity only (attributes with one value
// per point have no seams), so the real encoding orders its faces the same way (the
// tests check it).
//
// Reading: any Draco triangle mesh with positions; vertices are the position
// attribute's values (so points that differ only in another attribute, e.g. the two
// sides of a face-group seam in files written before the metadata, stay one vertex).
// Draco's decoders size their buffers by the counts a file declares, unchecked: those
// are checked against the file's size first (io/mesh_draco_header.h). Point clouds are
// refused: they hold no triangles, and Draco's point-cloud decoders have counts of their
// own (a 44-byte file found by fuzzing made Draco 1.5.5 allocate 1.1 GB).
#include "io/mesh_draco.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "io/mesh_draco_header.h"
#include "io/mesh_formats.h"

namespace eg::io {

namespace {

constexpr int kNormalBits = 10;
constexpr const char* kGroupName = "edge_group";          // per-face attribute of older files, as PLY's
constexpr const char* kGroupMetadata = "edge_group_zlib";  // geometry metadata entry
constexpr const char* kValueName = "value";                // as the PLY vertex property

// An attribute with one value per point (identity mapping), copied from `values`.
template <class T>
std::unique_ptr<draco::PointAttribute> attribute(draco::GeometryAttribute::Type type, draco::DataType data_type,
                                                 int components, const T* values, std::size_t count) {
  auto att = std::make_unique<draco::PointAttribute>();
  att->Init(type, static_cast<std::int8_t>(components), data_type, false, count);
  if (count > 0) att->buffer()->Write(0, values, count * components * sizeof(T));
  return att;
}

std::unique_ptr<draco::AttributeMetadata> named(const char* name) {
  auto metadata = std::make_unique<draco::AttributeMetadata>();
  metadata->AddEntryString("name", name);
  return metadata;
}

struct DracoMesh {
  std::unique_ptr<draco::Mesh> mesh;
  int position = -1, normal = -1, value = -1;  // attribute ids
};

// Positions, normals and values.
DracoMesh to_draco(const Mesh& mesh) {
  DracoMesh out;
  out.mesh = std::make_unique<draco::Mesh>();
  draco::Mesh& dm = *out.mesh;
  const std::size_t vertices = mesh.vertex_count(), triangles = mesh.triangle_count();
  dm.set_num_points(static_cast<std::uint32_t>(vertices));
  dm.SetNumFaces(triangles);
  const std::uint32_t* t = mesh.triangles.data();
  for (std::size_t f = 0; f < triangles; ++f)
    dm.SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)),
               {draco::PointIndex(t[3 * f]), draco::PointIndex(t[3 * f + 1]), draco::PointIndex(t[3 * f + 2])});
  const RecordLayout layout = layout_of(mesh);
  out.position =
      dm.AddAttribute(attribute(draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, mesh.positions.data(), vertices));
  if (layout.normals)
    out.normal =
        dm.AddAttribute(attribute(draco::GeometryAttribute::NORMAL, draco::DT_FLOAT32, 3, mesh.normals.data(), vertices));
  if (layout.values) {
    out.value =
        dm.AddAttribute(attribute(draco::GeometryAttribute::GENERIC, draco::DT_FLOAT32, 1, mesh.values.data(), vertices));
    dm.AddAttributeMetadata(out.value, named(kValueName));
  }
  return out;
}

// The probe: the mesh's connectivity with each vertex's index as its position (low and
// high 24 bits, exact in float), unquantized. Edgebreaker builds its corner table from
// the position attribute's mapping (the identity in both), not from its values, so the
// probe's faces come out in the order of the real encoding's.
std::unique_ptr<draco::Mesh> probe_of(const Mesh& mesh) {
  auto out = std::make_unique<draco::Mesh>();
  const std::size_t vertices = mesh.vertex_count(), triangles = mesh.triangle_count();
  out->set_num_points(static_cast<std::uint32_t>(vertices));
  out->SetNumFaces(triangles);
  const std::uint32_t* t = mesh.triangles.data();
  for (std::size_t f = 0; f < triangles; ++f)
    out->SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)),
                 {draco::PointIndex(t[3 * f]), draco::PointIndex(t[3 * f + 1]), draco::PointIndex(t[3 * f + 2])});
  std::vector<float> ids(3 * vertices, 0.0f);
  for (std::size_t v = 0; v < vertices; ++v) {
    ids[3 * v] = float(v & 0xFFFFFF);
    ids[3 * v + 1] = float(v >> 24);
  }
  out->AddAttribute(attribute(draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, ids.data(), vertices));
  return out;
}

// The quantization bits for positions: `requested`, capped where the quantization step
// gets below half a float step of the largest coordinate (more bits change nothing).
int position_bits(const Mesh& mesh, int requested) {
  const std::size_t n = mesh.vertex_count();
  if (n == 0) return requested;
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = mesh.positions[a];
  double largest = 0;  // the largest coordinate's magnitude
  for (std::size_t v = 0; v < n; ++v)
    for (int a = 0; a < 3; ++a) {
      const float x = mesh.positions[3 * v + a];
      lo[a] = std::min(lo[a], x);
      hi[a] = std::max(hi[a], x);
      largest = std::max(largest, double(std::fabs(x)));
    }
  double extent = 0;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, double(hi[a]) - double(lo[a]));
  if (!(extent > 0) || !std::isfinite(extent) || !std::isfinite(largest)) return 1;  // one point, or all at one position
  // Float spacing at the largest coordinate; one bit more than the steps of that size
  // across the extent puts every quantized value within half a float step.
  const double ulp = std::ldexp(1.0, std::ilogb(std::max(largest, double(FLT_MIN))) - 23);
  const int lossless = int(std::ceil(std::log2(extent / ulp))) + 1;
  return std::max(1, std::min(requested, lossless));
}

// position_bits 0: positions lossless (the probe's). Without triangles Edgebreaker has
// nothing to code, and quantizing no points crashes Draco: sequential coding, quantized
// only when there are points; Edgebreaker refusing a mesh (e.g. "All triangles are
// degenerate") falls back to sequential coding too. The probe and the real encoding
// take the same way (it depends on the connectivity only).
// `box`: positions quantized over that cube rather than the mesh's bounding box.
void encode(const draco::Mesh& dm, int position_bits, const std::string& path, draco::EncoderBuffer& out,
            std::size_t* points = nullptr, std::size_t* faces = nullptr, const QuantizationBox* box = nullptr) {
  const bool has_triangles = dm.num_faces() > 0;
  const auto run = [&](draco::MeshEncoderMethod method) {
    draco::Encoder encoder;
    if (dm.num_points() > 0) {
      if (box)
        encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, position_bits, 3,
                                                 box->origin.data(), box->range);
      else if (position_bits > 0)
        encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
      encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, kNormalBits);
    }
    encoder.SetEncodingMethod(method);
    encoder.SetTrackEncodedProperties(true);
    out.Clear();
    const draco::Status status = encoder.EncodeMeshToBuffer(dm, &out);
    if (status.ok()) {
      if (points) *points = encoder.num_encoded_points();
      if (faces) *faces = encoder.num_encoded_faces();
    }
    return status;
  };
  draco::Status status = run(has_triangles ? draco::MESH_EDGEBREAKER_ENCODING : draco::MESH_SEQUENTIAL_ENCODING);
  if (!status.ok() && has_triangles) status = run(draco::MESH_SEQUENTIAL_ENCODING);
  if (!status.ok())
    throw Error(ErrorCode::Internal, "cannot write " + path + ": Draco encoder: " + status.error_msg_string());
}

// The face groups in the order a decoder returns the faces of encode(to_draco(mesh)).
std::vector<std::uint8_t> groups_in_decoded_order(const Mesh& mesh, const std::string& path) {
  draco::EncoderBuffer encoded;
  encode(*probe_of(mesh), 0, path, encoded);
  draco::DecoderBuffer buffer;
  buffer.Init(encoded.data(), encoded.size());
  auto decoded = draco::Decoder().DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) throw Error(ErrorCode::Internal, "cannot write " + path + ": Draco cannot decode its own probe");
  const draco::Mesh& d = *decoded.value();
  const draco::PointAttribute* position = d.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!position) throw Error(ErrorCode::Internal, "cannot write " + path + ": Draco probe lost its vertex ids");
  auto vertex_of = [&](draco::PointIndex p) {
    float id[3];
    position->ConvertValue<float, 3>(position->mapped_index(p), id);
    return std::uint32_t(id[0]) | std::uint32_t(id[1]) << 24;
  };

  // Original faces by their sorted corners; a face that occurs twice is used in order.
  struct Face {
    std::array<std::uint32_t, 3> corners;  // sorted
    std::uint32_t index;
    bool operator<(const Face& o) const { return corners < o.corners; }
  };
  auto sorted = [](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    std::array<std::uint32_t, 3> s{a, b, c};
    std::sort(s.begin(), s.end());
    return s;
  };
  const std::size_t triangles = mesh.triangle_count();
  const std::uint32_t* t = mesh.triangles.data();
  std::vector<Face> faces(triangles);
  for (std::size_t f = 0; f < triangles; ++f) faces[f] = {sorted(t[3 * f], t[3 * f + 1], t[3 * f + 2]), std::uint32_t(f)};
  std::stable_sort(faces.begin(), faces.end());
  std::vector<bool> used(triangles, false);
  std::vector<std::uint8_t> groups(d.num_faces());
  for (draco::FaceIndex f(0); f < d.num_faces(); ++f) {
    std::uint32_t c[3];
    for (int k = 0; k < 3; ++k) c[k] = vertex_of(d.face(f)[k]);
    const Face key{sorted(c[0], c[1], c[2]), 0};
    auto it = std::lower_bound(faces.begin(), faces.end(), key);
    while (it != faces.end() && it->corners == key.corners && used[std::size_t(it - faces.begin())]) ++it;
    if (it == faces.end() || it->corners != key.corners)
      throw Error(ErrorCode::Internal, "cannot write " + path + ": Draco probe returned an unknown face");
    used[std::size_t(it - faces.begin())] = true;
    groups[f.value()] = mesh.face_groups[it->index];
  }
  return groups;
}

std::vector<std::uint8_t> deflate(const std::vector<std::uint8_t>& bytes) {
  uLongf size = compressBound(uLong(bytes.size()));
  std::vector<std::uint8_t> out(size);
  if (compress2(out.data(), &size, bytes.data(), uLong(bytes.size()), Z_DEFAULT_COMPRESSION) != Z_OK)  // level 9: 10x the time, 10 % smaller
    throw Error(ErrorCode::Internal, "zlib cannot compress the face groups");
  out.resize(size);
  return out;
}

// Whether an attribute's values are numbers Draco converts. Its converter reads a bool
// attribute's bytes as C++ bool, and a byte other than 0 or 1 is then undefined behaviour
// (a fuzzed file with bool positions): such attributes are not read.
bool numeric(const draco::PointAttribute& att) {
  const draco::DataType t = att.data_type();
  return t != draco::DT_BOOL && t != draco::DT_INVALID && t < draco::DT_TYPES_COUNT;
}

// The numeric attribute of `type` (and metadata name, for generic ones) or of
// `unique_id`, or null.
const draco::PointAttribute* find_attribute(const draco::PointCloud& pc, draco::GeometryAttribute::Type type,
                                            const char* name, int unique_id, int components) {
  const draco::PointAttribute* att = nullptr;
  if (unique_id >= 0) {
    att = pc.GetAttributeByUniqueId(static_cast<std::uint32_t>(unique_id));
  } else if (!name) {
    att = pc.GetNamedAttribute(type);
  } else if (const draco::GeometryMetadata* metadata = pc.GetMetadata()) {
    if (const draco::AttributeMetadata* entry = metadata->GetAttributeMetadataByStringEntry("name", name))
      att = pc.GetAttributeByUniqueId(entry->att_unique_id());
  }
  return att && att->num_components() == components && numeric(*att) ? att : nullptr;
}

// The face groups of a decoded mesh: the metadata of our files, or the per-face
// attribute of older ones. Empty when there are none.
Buffer<std::uint8_t> decoded_groups(const std::string& path, const draco::Mesh& m) {
  Buffer<std::uint8_t> groups;
  const draco::GeometryMetadata* metadata = m.GetMetadata();
  std::vector<std::uint8_t> packed;
  if (metadata && metadata->GetEntryBinary(kGroupMetadata, &packed)) {
    groups.resize(m.num_faces());
    uLongf size = uLongf(groups.size());
    if (uncompress(groups.data(), &size, packed.data(), uLong(packed.size())) != Z_OK || size != groups.size())
      throw_invalid(path, "corrupt face groups in the Draco metadata (not " + std::to_string(m.num_faces()) +
                              " zlib-compressed bytes)");
    return groups;
  }
  if (const draco::PointAttribute* att = find_attribute(m, draco::GeometryAttribute::GENERIC, kGroupName, -1, 1)) {
    groups.resize(m.num_faces());
    for (draco::FaceIndex f(0); f < m.num_faces(); ++f)
      att->ConvertValue<std::uint8_t, 1>(att->mapped_index(m.face(f)[0]), &groups[f.value()]);
  }
  return groups;
}

Mesh from_draco(const std::string& path, const draco::Mesh& pc, int position_id, int normal_id, int value_id) {
  const draco::PointAttribute* position = find_attribute(pc, draco::GeometryAttribute::POSITION, nullptr, position_id, 3);
  if (!position) throw_invalid(path, "Draco file has no 3D positions (of a number type)");
  const draco::PointAttribute* normal = find_attribute(pc, draco::GeometryAttribute::NORMAL, nullptr, normal_id, 3);
  const draco::PointAttribute* value = find_attribute(pc, draco::GeometryAttribute::GENERIC, kValueName, value_id, 1);
  const std::size_t vertices = position->size();
  if (vertices > UINT32_MAX) throw Error(ErrorCode::Unsupported, path + ": more than 2^32 - 1 vertices");

  Mesh mesh;
  mesh.positions.resize(3 * vertices);
  for (std::size_t v = 0; v < vertices; ++v)
    if (!position->ConvertValue<float, 3>(draco::AttributeValueIndex(static_cast<std::uint32_t>(v)), &mesh.positions[3 * v]))
      throw_invalid(path, "Draco positions cannot be read as floats");
  // A vertex's normal and value are those of any of its points (a file we wrote has one each).
  if (normal) mesh.normals.assign(3 * vertices, 0.0f);
  if (value) mesh.values.assign(vertices, 0.0f);
  for (draco::PointIndex p(0); p < pc.num_points(); ++p) {
    const std::uint32_t v = position->mapped_index(p).value();
    if (normal) normal->ConvertValue<float, 3>(normal->mapped_index(p), &mesh.normals[3 * v]);
    if (value) value->ConvertValue<float, 1>(value->mapped_index(p), &mesh.values[v]);
  }
  const std::size_t triangles = pc.num_faces();
  mesh.triangles.resize(3 * triangles);
  for (draco::FaceIndex f(0); f < pc.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) mesh.triangles[3 * f.value() + k] = position->mapped_index(pc.face(f)[k]).value();
  mesh.face_groups = decoded_groups(path, pc);
  return mesh;
}

}  // namespace

void check_draco_options(const MeshWriteOptions& options, const std::string& path) {
  if (options.draco_bits < 1 || options.draco_bits > 30)
    throw Error(ErrorCode::InvalidArgument, "cannot write " + path + ": Draco position bits must be 1 to 30, not " +
                                                std::to_string(options.draco_bits));
}

DracoBytes encode_draco(const Mesh& mesh, const MeshWriteOptions& options, bool face_groups, const std::string& path) {
  check_draco_options(options, path);
  DracoMesh dm = to_draco(mesh);
  if (face_groups && layout_of(mesh).face_groups && mesh.triangle_count() > 0) {
    if (!dm.mesh->metadata()) dm.mesh->AddMetadata(std::make_unique<draco::GeometryMetadata>());
    dm.mesh->metadata()->AddEntryBinary(kGroupMetadata, deflate(groups_in_decoded_order(mesh, path)));
  }
  draco::EncoderBuffer buffer;
  DracoBytes out;
  encode(*dm.mesh, position_bits(mesh, options.draco_bits), path, buffer, &out.points, &out.faces);
  out.bytes.assign(buffer.data(), buffer.size());
  auto id = [&](int att) { return att < 0 ? -1 : int(dm.mesh->attribute(att)->unique_id()); };
  out.position_id = id(dm.position);
  out.normal_id = id(dm.normal);
  out.value_id = id(dm.value);
  return out;
}

std::string encode_draco_in_box(const Mesh& mesh, int bits, const QuantizationBox& box, const std::string& path) {
  if (bits < 1 || bits > 30)
    throw Error(ErrorCode::InvalidArgument, "cannot write " + path + ": Draco position bits must be 1 to 30, not " +
                                                std::to_string(bits));
  Mesh positions_only;
  positions_only.positions = mesh.positions;
  positions_only.triangles = mesh.triangles;
  const DracoMesh dm = to_draco(positions_only);
  draco::EncoderBuffer buffer;
  encode(*dm.mesh, bits, path, buffer, nullptr, nullptr, &box);
  return std::string(buffer.data(), buffer.size());
}

void write_drc(AtomicFile& file, const Mesh& mesh, const MeshWriteOptions& options) {
  const DracoBytes encoded = encode_draco(mesh, options, true, file.path());
  file.write(encoded.bytes.data(), encoded.bytes.size());
}

Mesh decode_draco(const std::string& path, std::string_view bytes, int position_id, int normal_id, int value_id) {
  draco_mesh_counts(path, bytes);  // a mesh of bitstream 2.2 whose counts the file can hold
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  auto decoded = draco::Decoder().DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) throw_invalid(path, "corrupt Draco mesh (" + decoded.status().error_msg_string() + ")");
  return from_draco(path, *decoded.value(), position_id, normal_id, value_id);
}

Mesh read_drc(const std::string& path, std::string_view bytes) { return decode_draco(path, bytes); }

}  // namespace eg::io
