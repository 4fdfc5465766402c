// Draco encoding shared by the .drc writer and the glTF writer's
// KHR_draco_mesh_compression primitives (io/mesh_draco.cpp, io/mesh_gltf.cpp), and
// decoding shared by their readers.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "edgegroups/edgegroups.h"

namespace eg::io {

// A mesh as Draco bytes: Edgebreaker connectivity, positions quantized to
// options.draco_bits, normals to 10 bits, values (generic attribute "value") lossless.
struct DracoBytes {
  std::string bytes;
  int position_id = -1, normal_id = -1, value_id = -1;  // attribute unique ids (-1: absent)
  std::size_t points = 0, faces = 0;                    // as encoded
};

// Encodes positions, normals and values of `mesh` (validated). With `face_groups` (and
// a mesh that has them) the groups go into the geometry metadata in the order a decoder
// returns the faces, so the mesh stays welded for every Draco reader. Throws
// Error(InvalidArgument) for bad draco_bits, Error(Internal) when the encoder fails.
DracoBytes encode_draco(const Mesh& mesh, const MeshWriteOptions& options, bool face_groups, const std::string& path);

// The cube positions are quantized over: [origin, origin + range] on every axis.
struct QuantizationBox {
  std::array<float, 3> origin{};
  float range = 1.0f;
};

// Positions and triangles of `mesh` only, quantized to `bits` over `box` (Draco's
// explicit quantization: a decoder that skips the dequantization sees integers in
// [0, 2^bits - 1] that scale to the box, as neuroglancer's multi-resolution meshes
// need). Positions outside the box do not fit: the caller clamps them. Edgebreaker,
// sequential coding when it refuses the mesh. Throws as encode_draco.
std::string encode_draco_in_box(const Mesh& mesh, int bits, const QuantizationBox& box, const std::string& path);

// Decodes a Draco triangle mesh (point clouds are refused); `unique_ids` (position, normal, value; -1 to find
// them by type and name) pick the attributes, as a glTF file names them. Throws
// Error(InvalidInput) naming `path` for data that is not a Draco mesh.
Mesh decode_draco(const std::string& path, std::string_view bytes, int position_id = -1, int normal_id = -1,
                  int value_id = -1);

}  // namespace eg::io
