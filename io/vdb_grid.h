// What the .vdb writer (io/vdb_writer.cpp) and reader (io/vdb_source.cpp) share: which
// grid stores which voxel type, the metadata keys (documented in io/vdb_volume.h) and
// OpenVDB's exceptions turned into one-line eg::Errors. Includes OpenVDB: only for
// io/vdb_*.cpp.
#pragma once

#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <type_traits>

#include "edgegroups/edgegroups.h"
#include "engine/cut_policy.h"

namespace eg::io::vdb {

// The grid a voxel type is stored in, chosen so that every value converts exactly.
template <class T>
using StorageGrid = std::conditional_t<
    std::is_same_v<T, double>, openvdb::DoubleGrid,
    std::conditional_t<std::is_same_v<T, std::int32_t>, openvdb::Int32Grid,
                       std::conditional_t<std::is_same_v<T, std::uint32_t>, openvdb::Int64Grid, openvdb::FloatGrid>>>;

// Format 4: one grid per tile, its tree the tile's own samples at grid index = sample
// index, its apron (TileLayout below) in the grid's kApronKey string (io/vdb_apron.h).
// Formats 3 and 2 are read still: the apron in the tree (grid index = sample index +
// apron.below), format 2 with an apron of 0 below and 1 above (kFormat2Apron) and no
// apron keys. Format 1, one grid per z-slab of brick layers, is refused: convert again.
inline constexpr int kFormatVersion = 4;
inline constexpr int kOldestReadFormat = 2;
inline constexpr int kFirstApronBesideFormat = 4;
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
inline constexpr const char* kApronBelowKey = "edgegroups_apron_below";  // formats 3 and 4, first grid
inline constexpr const char* kApronAboveKey = "edgegroups_apron_above";
inline constexpr const char* kApronKey = "edgegroups_apron";  // format 4, every grid with an apron

// The samples each tile grid holds past its own tile on each axis (clipped to the volume),
// so that whatever a brick of cells inside the tile reads is in that one grid.
struct Apron {
  int below = 0, above = 0;
};
// What format 2 files hold: the one sample past a brick's last cell.
inline constexpr Apron kFormat2Apron{0, 1};

// Where tiles lie, for the writer and the reader: tile t of `tile` samples per edge holds,
// on an axis of n samples, samples [t tile - below, t tile + tile - 1 + above] clipped to
// [0, n - 1]. Format 4 (`beside`) stores the tile's own samples [t tile, t tile + tile - 1]
// in its tree at grid index = sample index, 8^3 leaves per 64^3 tile, and the rest beside
// it (io/vdb_apron.h). Formats 2 and 3 store the whole held box in the tree at grid index
// = sample index + apron.below, so that the held box of every tile but the first starts on
// a leaf boundary: a 64^3 tile then has 9^3 leaves.
struct TileLayout {
  std::int64_t tile = 64;
  Apron apron;
  bool beside = false;  // format 4: the apron is not in the tree
  std::int64_t held_lo(std::int64_t t) const { return std::max<std::int64_t>(0, t * tile - apron.below); }
  std::int64_t held_hi(std::int64_t t, std::int64_t n) const { return std::min(n - 1, t * tile + tile - 1 + apron.above); }
  // The samples the tree holds on one axis.
  std::int64_t tree_lo(std::int64_t t) const { return beside ? t * tile : held_lo(t); }
  std::int64_t tree_hi(std::int64_t t, std::int64_t n) const { return beside ? std::min(n - 1, t * tile + tile - 1) : held_hi(t, n); }
  int index_offset() const { return beside ? 0 : apron.below; }
};

// The apron `edgegroups brick` writes: the widest placement halo any run asks for (the
// central differences of normals and Macet, the BCC surface halo: engine/cut_policy.h) on
// both sides, plus the sample past a brick's last cell above. A brick read with its halo
// (accel/pipeline.cpp) is then one tile.
inline Apron widest_apron() noexcept {
  CutPolicy widest;
  widest.macet = Macet::Warp;
  int halo = 0;
  for (Cell cell : {Cell::Cube, Cell::Kuhn, Cell::Bcc}) halo = std::max(halo, placement_halo(widest, true, cell));
  return {halo, halo + 1};
}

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
