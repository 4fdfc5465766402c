// Draco (.drc): Google's compressed mesh format, through the Draco library.
//
// Writing: positions quantized to MeshWriteOptions::draco_bits, but to no more bits than
// the mesh's float coordinates resolve (position_bits: at most 25 whatever the mesh;
// Draco's encoder takes memory and time growing as 2^bits, 2 GB and 23 s at 30 bits for
// any mesh, while bits past float precision change nothing), normals to 10 bits
// (octahedral), face groups as a generic per-face uint8 attribute named "edge_group" in
// its metadata. Edgebreaker connectivity coding: on the paper's meshes it is about half
// the size of sequential coding at the same bits (bench/results/draco.md), and vertex
// and triangle order carry no meaning for a welded isosurface. It renumbers vertices and
// triangles; the geometry is the same up to quantization.
//
// Reading: any Draco triangle mesh with positions; vertices are the position
// attribute's values (so points that differ only in another attribute, e.g. the two
// sides of a face-group seam, stay one vertex). Draco's decoders size their buffers by
// the counts a file declares, unchecked: those are checked against the file's size
// first (io/mesh_draco_header.h). Point clouds are refused: they hold no triangles, and
// Draco's point-cloud decoders have counts of their own (a 44-byte file found by fuzzing
// made Draco 1.5.5 allocate 1.1 GB).
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "edgegroups/edgegroups.h"
#include "io/mesh_draco_header.h"
#include "io/mesh_formats.h"

namespace eg::io {

namespace {

constexpr int kNormalBits = 10;
constexpr const char* kGroupName = "edge_group";  // as the PLY face property

// An attribute with one value per point (identity mapping), copied from `values`.
template <class T>
std::unique_ptr<draco::PointAttribute> attribute(draco::GeometryAttribute::Type type, draco::DataType data_type,
                                                 int components, const T* values, std::size_t count) {
  auto att = std::make_unique<draco::PointAttribute>();
  att->Init(type, static_cast<std::int8_t>(components), data_type, false, count);
  if (count > 0) att->buffer()->Write(0, values, count * components * sizeof(T));
  return att;
}

std::unique_ptr<draco::Mesh> to_draco(const Mesh& mesh) {
  auto out = std::make_unique<draco::Mesh>();
  const std::size_t vertices = mesh.vertex_count(), triangles = mesh.triangle_count();
  out->set_num_points(static_cast<std::uint32_t>(vertices));
  out->SetNumFaces(triangles);
  const std::uint32_t* t = mesh.triangles.data();
  for (std::size_t f = 0; f < triangles; ++f)
    out->SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)),
                 {draco::PointIndex(t[3 * f]), draco::PointIndex(t[3 * f + 1]), draco::PointIndex(t[3 * f + 2])});
  out->AddAttribute(attribute(draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3, mesh.positions.data(), vertices));
  const RecordLayout layout = layout_of(mesh);
  if (layout.normals)
    out->AddAttribute(attribute(draco::GeometryAttribute::NORMAL, draco::DT_FLOAT32, 3, mesh.normals.data(), vertices));
  if (layout.face_groups) {
    // Per face: Draco splits the points on group borders, positions stay shared.
    const int id = out->AddPerFaceAttribute(
        attribute(draco::GeometryAttribute::GENERIC, draco::DT_UINT8, 1, mesh.face_groups.data(), triangles));
    auto metadata = std::make_unique<draco::AttributeMetadata>();
    metadata->AddEntryString("name", kGroupName);
    out->AddAttributeMetadata(id, std::move(metadata));
  }
  return out;
}

// Whether an attribute's values are numbers Draco converts. Its converter reads a bool
// attribute's bytes as C++ bool, and a byte other than 0 or 1 is then undefined behaviour
// (a fuzzed file with bool positions): such attributes are not read.
bool numeric(const draco::PointAttribute& att) {
  const draco::DataType t = att.data_type();
  return t != draco::DT_BOOL && t != draco::DT_INVALID && t < draco::DT_TYPES_COUNT;
}

// The face groups attribute of a decoded mesh, or null.
const draco::PointAttribute* group_attribute(const draco::PointCloud& pc) {
  const draco::GeometryMetadata* metadata = pc.GetMetadata();
  if (!metadata) return nullptr;
  const draco::AttributeMetadata* entry = metadata->GetAttributeMetadataByStringEntry("name", kGroupName);
  if (!entry) return nullptr;
  const draco::PointAttribute* att = pc.GetAttributeByUniqueId(entry->att_unique_id());
  return att && att->num_components() == 1 && numeric(*att) ? att : nullptr;
}

Mesh from_draco(const std::string& path, const draco::Mesh& dm) {
  const draco::PointAttribute* position = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!position || position->num_components() != 3 || !numeric(*position))
    throw_invalid(path, "Draco file has no 3D positions (of a number type)");
  const draco::PointAttribute* normal = dm.GetNamedAttribute(draco::GeometryAttribute::NORMAL);
  if (normal && (normal->num_components() != 3 || !numeric(*normal))) normal = nullptr;
  const std::size_t vertices = position->size();
  if (vertices > UINT32_MAX) throw Error(ErrorCode::Unsupported, path + ": more than 2^32 - 1 vertices");

  Mesh mesh;
  mesh.positions.resize(3 * vertices);
  for (std::size_t v = 0; v < vertices; ++v)
    if (!position->ConvertValue<float, 3>(draco::AttributeValueIndex(static_cast<std::uint32_t>(v)), &mesh.positions[3 * v]))
      throw_invalid(path, "Draco positions cannot be read as floats");
  if (normal) {
    // A vertex's normal is that of any of its points (a file we wrote has one each).
    mesh.normals.assign(3 * vertices, 0.0f);
    for (draco::PointIndex p(0); p < dm.num_points(); ++p)
      normal->ConvertValue<float, 3>(normal->mapped_index(p), &mesh.normals[3 * position->mapped_index(p).value()]);
  }

  const std::size_t triangles = dm.num_faces();
  mesh.triangles.resize(3 * triangles);
  for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) mesh.triangles[3 * f.value() + k] = position->mapped_index(dm.face(f)[k]).value();
  if (const draco::PointAttribute* groups = group_attribute(dm)) {
    mesh.face_groups.resize(triangles);
    for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
      groups->ConvertValue<std::uint8_t, 1>(groups->mapped_index(dm.face(f)[0]), &mesh.face_groups[f.value()]);
  }
  return mesh;
}

}  // namespace

void check_draco_options(const MeshWriteOptions& options, const std::string& path) {
  if (options.draco_bits < 1 || options.draco_bits > 30)
    throw Error(ErrorCode::InvalidArgument, "cannot write " + path + ": Draco position bits must be 1 to 30, not " +
                                                std::to_string(options.draco_bits));
}

namespace {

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

}  // namespace

void write_drc(AtomicFile& file, const Mesh& mesh, const MeshWriteOptions& options) {
  check_draco_options(options, file.path());
  const std::unique_ptr<draco::Mesh> dm = to_draco(mesh);
  // Without triangles Edgebreaker has nothing to code, and quantizing no points crashes
  // Draco: sequential coding, quantized only when there are points.
  const bool has_triangles = mesh.triangle_count() > 0;
  const auto encode = [&](draco::MeshEncoderMethod method, draco::EncoderBuffer& buffer) {
    draco::Encoder encoder;
    if (mesh.vertex_count() > 0) {
      encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits(mesh, options.draco_bits));
      encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, kNormalBits);
    }
    encoder.SetEncodingMethod(method);
    return encoder.EncodeMeshToBuffer(*dm, &buffer);
  };
  draco::EncoderBuffer buffer;
  draco::Status status = encode(has_triangles ? draco::MESH_EDGEBREAKER_ENCODING : draco::MESH_SEQUENTIAL_ENCODING, buffer);
  if (!status.ok() && has_triangles) {  // e.g. "All triangles are degenerate": Edgebreaker drops those
    buffer.Clear();
    status = encode(draco::MESH_SEQUENTIAL_ENCODING, buffer);
  }
  if (!status.ok())
    throw Error(ErrorCode::Internal, "cannot write " + file.path() + ": Draco encoder: " + status.error_msg_string());
  file.write(buffer.data(), buffer.size());
}

Mesh read_drc(const std::string& path, std::string_view bytes) {
  draco_mesh_counts(path, bytes);  // a mesh of bitstream 2.2 whose counts the file can hold
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  auto decoded = draco::Decoder().DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) throw_invalid(path, "corrupt Draco mesh (" + decoded.status().error_msg_string() + ")");
  return from_draco(path, *decoded.value());
}

}  // namespace eg::io
