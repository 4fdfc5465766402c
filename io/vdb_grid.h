// What the .vdb writer (io/vdb_writer.cpp) and reader (io/vdb_source.cpp) share: which
// grid stores which voxel type, the metadata keys (documented in io/vdb_volume.h) and
// OpenVDB's exceptions turned into one-line eg::Errors. Includes OpenVDB: only for
// io/vdb_*.cpp.
#pragma once

#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>
#include <type_traits>

#include "edgegroups/edgegroups.h"

namespace eg::io::vdb {

// The grid a voxel type is stored in, chosen so that every value converts exactly.
template <class T>
using StorageGrid = std::conditional_t<
    std::is_same_v<T, double>, openvdb::DoubleGrid,
    std::conditional_t<std::is_same_v<T, std::int32_t>, openvdb::Int32Grid,
                       std::conditional_t<std::is_same_v<T, std::uint32_t>, openvdb::Int64Grid, openvdb::FloatGrid>>>;

// Format 2: one grid per tile (format 1, one grid per z-slab of brick layers, is refused:
// convert again).
inline constexpr int kFormatVersion = 2;
inline constexpr const char* kFormatKey = "edgegroups_format";
inline constexpr const char* kDimsKey = "edgegroups_dims";
inline constexpr const char* kTypeKey = "edgegroups_voxel_type";
inline constexpr const char* kSpacingKey = "edgegroups_spacing";
inline constexpr const char* kOriginKey = "edgegroups_origin";
inline constexpr const char* kDirectionKey = "edgegroups_direction";  // mat4d, the 3x3 direction top left
inline constexpr const char* kBrickKey = "edgegroups_brick";
inline constexpr const char* kTileKey = "edgegroups_tile";
inline constexpr const char* kGridsKey = "edgegroups_grids";
inline constexpr const char* kBoxMinKey = "edgegroups_box_min";
inline constexpr const char* kBoxMaxKey = "edgegroups_box_max";

// Samples per tile edge for a brick size: whole bricks, at least 64 (a grid costs about
// 9 KB of node masks in the file, so tiles much smaller than 64^3 would bloat it).
inline constexpr std::int64_t tile_edge(std::int64_t brick) { return brick * ((64 + brick - 1) / brick); }

// The name of tile (i, j, k)'s grid; a volume of one tile is one grid named "density".
inline std::string tile_grid_name(std::int64_t tiles, std::int64_t i, std::int64_t j, std::int64_t k) {
  if (tiles == 1) return "density";
  return "density_" + std::to_string(i) + "_" + std::to_string(j) + "_" + std::to_string(k);
}
inline constexpr const char* kRangesKey = "edgegroups_brick_ranges";

// openvdb::initialize(), then the "__delayedload" metadata type unregistered: files
// then read it as opaque bytes and drop it (a temporary "__" type), so OpenVDB never
// trusts its leaf counts and sizes, which nothing checks against the tree (a corrupt
// one indexed past its arrays). It only speeds up partial reads; writing still adds it.
inline void initialize() {
  openvdb::initialize();
  if (openvdb::io::DelayedLoadMetadata::isRegisteredType()) openvdb::io::DelayedLoadMetadata::unregisterType();
}

// OpenVDB's message as one line (its texts may hold newlines).
inline std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

}  // namespace eg::io::vdb
