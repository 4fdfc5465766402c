// What the .vdb writer (io/vdb_writer.cpp) and reader (io/vdb_source.cpp) share: which
// grid stores which voxel type, the metadata keys (documented in io/vdb_volume.h) and
// OpenVDB's exceptions turned into one-line eg::Errors. Includes OpenVDB: only for
// io/vdb_*.cpp.
#pragma once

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

inline constexpr int kFormatVersion = 1;
inline constexpr const char* kFormatKey = "edgegroups_format";
inline constexpr const char* kDimsKey = "edgegroups_dims";
inline constexpr const char* kTypeKey = "edgegroups_voxel_type";
inline constexpr const char* kSpacingKey = "edgegroups_spacing";
inline constexpr const char* kOriginKey = "edgegroups_origin";
inline constexpr const char* kBrickKey = "edgegroups_brick";
inline constexpr const char* kSlabsKey = "edgegroups_slabs";
inline constexpr const char* kSlabKey = "edgegroups_slab";
inline constexpr const char* kSlabZKey = "edgegroups_slab_z";
inline constexpr const char* kRangesKey = "edgegroups_brick_ranges";

// OpenVDB's message as one line (its texts may hold newlines).
inline std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

}  // namespace eg::io::vdb
