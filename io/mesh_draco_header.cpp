#include "io/mesh_draco_header.h"

#include <draco/compression/config/compression_shared.h>
#include <draco/compression/point_cloud/point_cloud_decoder.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/varint_decoding.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/metadata/metadata_decoder.h>

#include "edgegroups/edgegroups.h"
#include "io/mesh_formats.h"

namespace eg::io {
namespace {

std::uint32_t varint(const std::string& path, draco::DecoderBuffer& buffer, const char* what) {
  std::uint32_t value = 0;
  if (!draco::DecodeVarint(&value, &buffer)) throw_invalid(path, std::string("corrupt Draco mesh (no ") + what + ")");
  return value;
}

}  // namespace

DracoCounts draco_mesh_counts(const std::string& path, std::string_view bytes) {
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::DracoHeader header{};
  const draco::Status status = draco::PointCloudDecoder::DecodeHeader(&buffer, &header);
  if (!status.ok()) throw_invalid(path, "not a Draco file (" + status.error_msg_string() + ")");
  if (header.encoder_type == draco::POINT_CLOUD) throw_invalid(path, "a Draco point cloud, not a triangle mesh (not read)");
  if (header.encoder_type != draco::TRIANGULAR_MESH) throw_invalid(path, "unknown Draco geometry type");
  if (header.version_major != 2 || header.version_minor != 2)
    throw_invalid(path, "Draco bitstream " + std::to_string(header.version_major) + "." +
                            std::to_string(header.version_minor) +
                            " is not read (only 2.2, which Draco writes since 1.3)");
  buffer.set_bitstream_version(DRACO_BITSTREAM_VERSION(2, 2));
  if (header.flags & METADATA_FLAG_MASK) {
    draco::GeometryMetadata metadata;
    if (!draco::MetadataDecoder().DecodeGeometryMetadata(&buffer, &metadata))
      throw_invalid(path, "corrupt Draco mesh (its metadata)");
  }
  DracoCounts counts;
  if (header.encoder_method == draco::MESH_SEQUENTIAL_ENCODING) {
    counts.faces = varint(path, buffer, "face count");
    counts.vertices = varint(path, buffer, "point count");
  } else if (header.encoder_method == draco::MESH_EDGEBREAKER_ENCODING) {
    counts.edgebreaker = true;
    std::uint8_t traversal = 0;
    if (!buffer.Decode(&traversal)) throw_invalid(path, "corrupt Draco mesh (no traversal type)");
    const std::uint64_t encoded_vertices = varint(path, buffer, "vertex count");
    counts.faces = varint(path, buffer, "face count");
    std::uint8_t attribute_data = 0;
    if (!buffer.Decode(&attribute_data)) throw_invalid(path, "corrupt Draco mesh (no attribute data count)");
    varint(path, buffer, "symbol count");
    counts.vertices = encoded_vertices + varint(path, buffer, "split symbol count");
  } else {
    throw_invalid(path, "unknown Draco mesh encoding " + std::to_string(header.encoder_method));
  }
  const std::uint64_t size = bytes.size();
  const std::uint64_t loose = counts.edgebreaker ? 0 : kDracoFacesPerByte * size;  // points no face uses
  if (counts.faces > kDracoFacesPerByte * size || counts.vertices > 3 * counts.faces + loose)
    throw_invalid(path, "corrupt Draco mesh: it claims " + std::to_string(counts.faces) + " faces and " +
                            std::to_string(counts.vertices) + " vertices in " + std::to_string(size) + " bytes");
  return counts;
}

}  // namespace eg::io
