// Bricked volumes in OpenVDB files: `edgegroups brick` converts any volume file into a
// .vdb (convert_to_vdb), and VdbSource reads boxes of samples back from it, or from a
// plain .vdb written by another tool. OpenVDB's headers stay in io/vdb_*.cpp: they are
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
// - The transform maps index (i, j, k) to origin + (i, j, k) * spacing (a uniform scale
//   when the spacing is, else a scale map), so world positions match the source file.
// - Grid metadata (every grid): edgegroups_format (int 1), edgegroups_dims (vec3i),
//   edgegroups_voxel_type ("uint16", ...), edgegroups_spacing and edgegroups_origin
//   (vec3d), edgegroups_brick (int), edgegroups_slabs (int: grids in the volume),
//   edgegroups_slab (int: this grid's index), edgegroups_slab_z (vec2i: the samples
//   z in [z0, z1) this grid holds). The last grid also carries edgegroups_brick_ranges:
//   text, "min max" per brick (BrickGrid closed boxes, bricks x fastest, finite samples
//   only, "nan nan" for a brick without any), each number printed so that it reads back
//   exactly. It is on the last grid because it is known only once every slice was read.
//
// Bounded memory: OpenVDB writes a grid from a tree in memory, so a large volume is
// written as several grids ("density_slab000", ...), one per z-slab of whole brick
// layers, each built, written and freed before the next slab is read. The file stays a
// standard single .vdb (one header, N grids; a subclass of io::Archive writes the grids
// one at a time instead of from one vector), every grid is a valid grid in the same
// index space, and VdbSource reads them back as one volume. A small volume is a single
// plain grid named "density". Peak memory while converting is about one slab of input
// samples plus its tree: slab depth = max(brick, whole brick layers holding at most
// VdbWriteOptions::slab_voxels samples).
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
  // Samples per slab grid (rounded down to whole brick layers, at least one). A volume
  // that fits in one slab is written as one grid. Lower it to force several slabs.
  std::int64_t slab_voxels = std::int64_t(1) << 26;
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
  std::int64_t slabs = 0;      // grids written
  std::int64_t leaves = 0;     // 8^3 leaf nodes stored
  std::int64_t tiles = 0;      // uniform tiles stored instead of leaves (8^3 or 128^3)
};

// Reads `input` (any format read_volume reads, z-slabs at a time) and writes `output`
// through a temporary file in its directory, renamed at the end: a failure leaves
// nothing. Progress in [0, 1] over the slices read; returning false cancels
// (Error(Cancelled)). Throws Error: InvalidArgument for bad options, the readers'
// errors for the input, IoError naming `output` when it cannot be written.
VdbWriteReport convert_to_vdb(const std::string& input, const ReadOptions& read_options, const std::string& output,
                              const VdbWriteOptions& options = {}, const ProgressCallback& progress = {});

// A VolumeSource over a .vdb file. With edgegroups metadata: the original dims, type,
// placement and stored ranges. Without (a plain .vdb from another tool): the first grid
// of a supported scalar type (float -> float32, double -> float64, int32 -> int32,
// int64 -> float64, exact up to 2^53); dims are its active-voxel bounding box (tiles
// included) and sample (0,0,0) is that box's minimum corner; every sample reads as
// getValue (inactive voxels give their stored or background value); spacing and origin
// come from the transform, which must be a scale and translation; no stored ranges.
// ReadOptions spacing and origin override the file's. Leaf data is loaded on demand
// (OpenVDB delayed loading): only the parts of the file a box touches are read, and
// at most a few slab grids are kept in memory. Throws Error(InvalidInput) for a corrupt
// or truncated file, Error(Unsupported) for a grid that is not scalar.
std::unique_ptr<VolumeSource> open_vdb_source(const std::string& path, const ReadOptions& options = {});

}  // namespace eg::io
