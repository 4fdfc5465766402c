// One switch from a runtime VoxelType to the C++ type, for every templated algorithm.
#pragma once

#include <cstdint>
#include <type_traits>

#include "edgegroups/edgegroups.h"

namespace eg {

// Calls f(tag) where tag is a null `const T*` for the voxel type's C++ type T, and
// returns its result: `with_voxel_type(v.type, [&](auto tag) { using T = ...; })`.
template <class F>
decltype(auto) with_voxel_type(VoxelType type, F&& f) {
  switch (type) {
    case VoxelType::UInt8: return f(static_cast<const std::uint8_t*>(nullptr));
    case VoxelType::Int8: return f(static_cast<const std::int8_t*>(nullptr));
    case VoxelType::UInt16: return f(static_cast<const std::uint16_t*>(nullptr));
    case VoxelType::Int16: return f(static_cast<const std::int16_t*>(nullptr));
    case VoxelType::UInt32: return f(static_cast<const std::uint32_t*>(nullptr));
    case VoxelType::Int32: return f(static_cast<const std::int32_t*>(nullptr));
    case VoxelType::Float32: return f(static_cast<const float*>(nullptr));
    case VoxelType::Float64: return f(static_cast<const double*>(nullptr));
  }
  throw Error(ErrorCode::InvalidArgument, "unknown voxel type");
}

template <class Tag>
using voxel_of = std::remove_const_t<std::remove_pointer_t<Tag>>;

}  // namespace eg
