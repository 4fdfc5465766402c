// Neuroglancer's "precomputed" multi-resolution mesh format (neuroglancer_multilod_draco),
// written as one level of detail whose fragments are the bricks of an out-of-core
// extraction (docs/neuroglancer_pieces.md says what and why):
//
//   DIR/info                       JSON: @type, vertex_quantization_bits, transform
//                                  (index space to world), lod_scale_multiplier,
//                                  segment_properties
//   DIR/1.index                    the manifest: chunk shape (the brick, in cells), grid
//                                  origin 0, one lod, each fragment's brick coordinates
//                                  and byte size, the fragments in Z-curve order
//   DIR/1                          the fragments' Draco meshes, concatenated in that order
//   DIR/segment_properties/info    segment 1's label, so that viewers list it
//
// The "stored model" space is the volume's index space (a sample per unit), so a brick is
// a cube of B units whatever the spacing, as Draco's one quantization range per
// attribute needs; `transform` places it in world coordinates.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg::io {

// Where the fragments live: the bricks and the index-to-world map of the volume.
struct PrecomputedGrid {
  Dims dims{0, 0, 0};       // samples of the volume (for the vertices' grid edges)
  std::int64_t brick = 64;  // cells per brick edge: the chunk shape
  int bits = 16;            // vertex_quantization_bits: 10 or 16
  Vec3 spacing{1.0, 1.0, 1.0};
  Vec3 origin{0.0, 0.0, 0.0};
  Mat3 direction = kIdentity;
};

// The segment the mesh is written as (its files are "1.index" and "1").
inline constexpr std::uint64_t kPrecomputedSegment = 1;

// The grid for a volume's bricks; `bits` other than 10 and 16 (the two neuroglancer
// takes) throw Error(InvalidArgument).
PrecomputedGrid precomputed_grid(const VolumeInfo& info, std::int64_t brick, int bits);

// One fragment: the Draco mesh of `triangle_count` triangles (ids into `positions`,
// world coordinates as the extraction gives them, and `vertex_edges`, each vertex's grid
// edge, engine/grid_keys.h) of brick `coords`. Its vertices are the ones the triangles
// use, in order of first use; they go to index space and are quantized over the brick's
// box, which must hold them. The quality mode's vertex moves can push a vertex a little
// out of its brick, so before quantizing, a vertex on a grid edge that lies in a brick
// face (or a brick edge line) is put back onto that face (line): it then has one
// position in every fragment that holds it, and the fragments meet without cracks;
// after that any vertex still outside the box is clamped into it. In plain mode neither
// changes a vertex (but for float rounding). The same triangles give the same bytes.
std::string encode_fragment(const PrecomputedGrid& grid, const Dims& coords, const float* positions,
                            const std::uint64_t* vertex_edges, const std::uint32_t* triangles,
                            std::size_t triangle_count, const std::string& path);

struct FragmentEntry {
  Dims coords{0, 0, 0};     // brick coordinates: the octree node at lod 0
  std::uint32_t bytes = 0;  // its Draco mesh's size in the data file
};

// The order of fragments in the manifest and the data file: the indices of `fragments`
// (of distinct bricks) sorted by the Z-curve code of their coordinates.
std::vector<std::size_t> zcurve_order(const std::vector<FragmentEntry>& fragments);

// The manifest's bytes for `fragments` (in Z-curve order of their coordinates, else
// Error(Internal)).
std::string precomputed_manifest(const PrecomputedGrid& grid, const std::vector<FragmentEntry>& fragments);
// The info file's JSON.
std::string precomputed_info(const PrecomputedGrid& grid);

// Creates `dir` when missing (its parent must exist) and checks that its files can be
// written: Error(IoError) otherwise. Returns the data file's path.
std::string prepare_precomputed_dir(const std::string& dir);
// Writes info, the manifest and the segment properties (labelled `label`) into `dir`,
// each all or nothing, after the data file is in place.
void write_precomputed_metadata(const std::string& dir, const PrecomputedGrid& grid,
                                const std::vector<FragmentEntry>& fragments, const std::string& label);

// A manifest read back (for checks and readers): Error(InvalidInput) naming `path` for
// bytes that are not a single-lod manifest.
struct PrecomputedManifest {
  float chunk_shape[3] = {0, 0, 0}, grid_origin[3] = {0, 0, 0};
  float lod_scale = 0, vertex_offset[3] = {0, 0, 0};
  std::vector<FragmentEntry> fragments;
};
PrecomputedManifest parse_precomputed_manifest(std::string_view bytes, const std::string& path);

}  // namespace eg::io
