// Bricked volumes in OpenVDB files: `edgegroups brick` converts any volume file into a
// .vdb (convert_to_vdb), and open_vdb_source reads boxes of samples back from it (the
// tiled source, io/vdb_tiled_source.cpp), or from a plain .vdb written by another tool
// (io/vdb_plain_source.cpp). OpenVDB's headers stay in io/vdb_*.cpp: they are
// very heavy to compile.
//
// What a converted file holds
// - Values are kept exactly, bit for bit (NaN payloads and -0.0 included): uint8, int8,
//   uint16, int16 and float32 go into a FloatGrid (float holds every 8- and 16-bit
//   integer), int32 into an Int32Grid, uint32 into an Int64Grid, float64 into a
//   DoubleGrid. read_box casts back to the original type.
// - Every sample of the volume is an active voxel; nothing outside is (background 0), so
//   another tool sees the volume's extent as the grid's active bounding box. Uniform
//   8^3 blocks become active tiles, and 128^3 regions of one value larger tiles. We do
//   not use tools::prune: its tolerance test treats NaN as equal to everything and -0.0
//   as 0.0; our uniformity test compares bits.
// - Grid index = sample index, and the transform maps grid index (i, j, k) to origin +
//   (i, j, k) * spacing (a uniform scale when the spacing is, else a scale map, then the
//   translation), so world positions match the source file.
// - One grid per tile: the volume is cut into cubes of `tile` samples (whole bricks, at
//   least 64: vdb::tile_edge), and tile (i, j, k) is the grid "density_i_j_k", in file
//   order x fastest ("density" alone when the volume is one tile). Its tree holds the
//   tile's own samples, so every grid is an ordinary grid in the same index space and
//   another tool can read any of them, or all of them as parts of one volume. Each grid
//   also holds an apron (vdb::TileLayout): b sample layers below its tile and a above, on
//   every axis, clipped to the volume (tile i holds samples [i tile - b, i tile + tile - 1
//   + a]), stored beside the tree as the string edgegroups_apron (io/vdb_apron.h: the
//   samples of the held box outside the tile, compressed like the tree). The writer's b
//   and a (vdb::widest_apron) come from the widest stencil the engine declares
//   (placement_halo, engine/cut_policy.h: the central differences of normals and Macet,
//   one sample): b = 1, a = 2, the one sample past a brick's last cell plus that halo. A
//   brick of cells inside a tile, read with its halo in any mode, so reads that one tile
//   instead of up to 27, and each tile is decoded once (the opt-in --isovalue-distance
//   measure reads kIsovalueDistanceHalo samples further: its bricks still read
//   neighbouring tiles). Why beside the tree: in it (format 3) the + sides' 2-3 sample
//   layers took a whole layer of 8^3 leaves each, 9^3 leaves per 64^3 tile instead of
//   8^3 and a file 1.35x the tiles alone on 1024^3; beside it, 1.06x
//   (bench/results/out_of_core.md, 2026-12-24). `brick --no-apron` (VdbWriteOptions::apron
//   false) writes none (apron keys 0): a brick's halo then reads neighbouring tiles.
// - No "__delayedload" metadata (OpenVDB's per-leaf index for delayed loading: it costs a
//   second compression of every leaf, and our reader reads tiles whole), and the header's
//   UUID is a hash of the grids instead of random: the same input and options give the
//   same file, byte for byte, whatever the thread count.
// - File metadata: edgegroups_index (string), the position of every grid in the file
//   (io/vdb_index.h, 36 characters a grid), so that opening the file reads the index
//   instead of every grid's descriptor (a random read of the disk per tile). Reserved
//   before the first grid and filled in after the last; `brick --no-index`
//   (VdbWriteOptions::index false) writes none, as files from before the index, which are
//   read as before, through the descriptor walk. Other tools ignore it.
// - Grid metadata. Every grid: edgegroups_format (int 4), edgegroups_box_min and
//   edgegroups_box_max (vec3i: the sample indices it holds, apron included, inclusive),
//   edgegroups_apron (string, io/vdb_apron.h) when it holds any apron.
//   The first grid also: edgegroups_dims (vec3i), edgegroups_voxel_type ("uint16", ...),
//   edgegroups_spacing and edgegroups_origin (vec3d), edgegroups_direction (mat4d),
//   edgegroups_brick (int), edgegroups_tile (int: samples per tile edge),
//   edgegroups_grids (int: tiles in the file), edgegroups_apron_below and
//   edgegroups_apron_above (int: b and a, each 0 to tile). The last grid also
//   carries edgegroups_brick_ranges: text, "min max" per brick (BrickGrid closed boxes,
//   bricks x fastest, finite samples only, "nan nan" for a brick without any), each
//   number printed so that it reads back exactly. It is on the last grid because it is
//   known only once every slice was read.
//
// Why tiles. OpenVDB writes a grid from a tree in memory, and reads a grid either whole
// or leaf by leaf through delayed loading (a memory map, a system call and an allocation
// per leaf: it read at a third of in-core extraction speed). Small grids give both
// bounded memory and fast reads: the writer builds, compresses (in parallel) and writes
// a few tiles at a time while it streams a layer of tiles' input slices, and the reader
// (io/vdb_tiled_source.cpp) reads a tile grid whole with one read, decodes a format-4 tree
// straight from its checked bytes into a dense tile (io/vdb_tree_decode.h: no OpenVDB tree
// is built), and keeps the tiles it used last in a cache of ReadOptions::cache_bytes. A
// subclass of io::Archive writes the grids one
// at a time instead of from one vector; the file stays a standard single .vdb (one
// header, N grids). Peak memory while converting is one tile layer of input samples
// (plus its apron's b + a slices) and a few tiles' trees. The reader copies a box from
// the fewest tiles whose held samples cover it: one when it fits in one.
//
// Older files. Format 3 (2026-12-24, before the apron moved beside the tree) is read: its
// tree holds the whole held box at grid index = sample index + b (so that a held box
// starts on a leaf boundary), no edgegroups_apron. Format 2 (before that) too: b = 0, a = 1
// in the tree and no apron keys (grid index = sample index); a brick with a halo there
// reads neighbouring tiles. Format 1 (one grid per z-slab of brick layers) is refused
// with a message to convert again.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "edgegroups/edgegroups.h"

namespace eg::io {

enum class VdbCompression { Blosc, Zip, None };
const char* vdb_compression_name(VdbCompression c) noexcept;  // "blosc", "zip", "none"
std::optional<VdbCompression> parse_vdb_compression(std::string_view name) noexcept;

struct VdbWriteOptions {
  std::int64_t brick = 64;  // samples per brick edge for the stored ranges: a multiple of 8
  VdbCompression compression = VdbCompression::Blosc;
  // Samples per tile edge: a multiple of `brick` (0: vdb::tile_edge(brick), at least 64).
  std::int64_t tile = 0;
  // Each tile's apron (1 sample below and 2 above, io/vdb_apron.h); false: none, so that
  // a brick read with a halo reads neighbouring tiles (for comparing sizes).
  bool apron = true;
  // The grid index in the file metadata (io/vdb_index.h: opening reads it instead of
  // every grid's descriptor); false: none, as files written before it (for comparing).
  bool index = true;
};

// What convert_to_vdb did.
struct VdbWriteReport {
  Dims dims{0, 0, 0};
  VoxelType type = VoxelType::UInt8;
  std::int64_t bytes_in = 0;   // voxel bytes read (decompressed)
  std::int64_t bytes_out = 0;  // size of the .vdb
  double seconds = 0.0;
  double mb_per_second = 0.0;  // bytes_in / 1e6 / seconds
  std::int64_t bricks = 0;     // bricks of the stored ranges
  std::int64_t grids = 0;      // tile grids written
  std::int64_t tile = 0;       // samples per tile edge
  std::int64_t leaves = 0;     // 8^3 leaf nodes stored
  std::int64_t tiles = 0;      // uniform tiles stored instead of leaves (8^3 or 128^3)
  std::int64_t apron_bytes = 0;  // the tiles' stored aprons (io/vdb_apron.h), part of bytes_out
};

// Reads `input` (any format read_volume reads, z-slabs at a time) and writes `output`
// through a temporary file in its directory, renamed at the end: a failure leaves
// nothing. Progress in [0, 1] over the slices read; returning false cancels
// (Error(Cancelled)). Throws Error: InvalidArgument for bad options or an output not
// ending in .vdb, the readers'
// errors for the input, IoError naming `output` when it cannot be written.
VdbWriteReport convert_to_vdb(const std::string& input, const ReadOptions& read_options, const std::string& output,
                              const VdbWriteOptions& options = {}, const ProgressCallback& progress = {});

// A VolumeSource over a .vdb file, after the structural check of io/vdb_validate.h.
// With edgegroups metadata (and no ReadOptions::grid): the original dims, type,
// placement (direction included) and stored ranges, read a tile grid at a time, only the
// tiles a box touches, the tiles used last kept up to ReadOptions::cache_bytes.
// Otherwise (a plain .vdb from another tool, or a grid named by ReadOptions::grid): that
// grid, or the file's only grid of a supported scalar type (several are an
// Error(InvalidInput) listing them): float -> float32, double -> float64, int32 -> int32,
// int64 -> float64 (exact up to 2^53). Inactive voxels read as the background (or their
// tile's value), as OpenVDB means them: the volume is the active-voxel bounding box
// padded by one voxel on every side, so a fog volume or a level set closes; sample
// (0,0,0) is the padded box's minimum corner. Spacing, direction and origin come from the
// grid's transform, which must be linear (any affine map). A "level set" class grid sets
// VolumeInfo::level_set. Leaf data is loaded on demand (OpenVDB delayed loading) once
// every chunk has been checked. ReadOptions spacing and origin override the file's.
// Throws Error(InvalidInput) for a corrupt or truncated file, Error(Unsupported) for a
// grid that is not scalar.
std::unique_ptr<VolumeSource> open_vdb_source(const std::string& path, const ReadOptions& options = {});

}  // namespace eg::io
