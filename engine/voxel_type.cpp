// Voxel types (sizes, names, aliases), VolumeView::validate and value_range.
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>

#include "edgegroups/edgegroups.h"
#include "engine/orientation.h"
#include "engine/voxel_dispatch.h"

namespace eg {

std::size_t voxel_size(VoxelType type) noexcept {
  switch (type) {
    case VoxelType::UInt8:
    case VoxelType::Int8: return 1;
    case VoxelType::UInt16:
    case VoxelType::Int16: return 2;
    case VoxelType::UInt32:
    case VoxelType::Int32:
    case VoxelType::Float32: return 4;
    case VoxelType::Float64: return 8;
  }
  return 0;  // not a VoxelType (a bad cast): callers treat 0 as invalid
}

const char* voxel_type_name(VoxelType type) noexcept {
  switch (type) {
    case VoxelType::UInt8: return "uint8";
    case VoxelType::Int8: return "int8";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Int16: return "int16";
    case VoxelType::UInt32: return "uint32";
    case VoxelType::Int32: return "int32";
    case VoxelType::Float32: return "float32";
    case VoxelType::Float64: return "float64";
  }
  return "unknown";
}

std::optional<VoxelType> parse_voxel_type(std::string_view name) noexcept {
  // Lower case with runs of blanks folded to one space, so "Unsigned  Char" matches. A
  // fixed buffer keeps this noexcept; no alias is anywhere near that long.
  char key[32];
  std::size_t n = 0;
  for (char c : name) {
    const bool blank = std::isspace(static_cast<unsigned char>(c));
    if (blank && (n == 0 || key[n - 1] == ' ')) continue;
    if (n == sizeof key - 1) return std::nullopt;
    key[n++] = blank ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (n > 0 && key[n - 1] == ' ') --n;
  const std::string_view folded(key, n);

  // Our names, C names and every NRRD spelling of the types we support.
  struct Alias {
    const char* name;
    VoxelType type;
  };
  static constexpr Alias kAliases[] = {
      {"uint8", VoxelType::UInt8},
      {"uint8_t", VoxelType::UInt8},
      {"uchar", VoxelType::UInt8},
      {"unsigned char", VoxelType::UInt8},
      {"int8", VoxelType::Int8},
      {"int8_t", VoxelType::Int8},
      {"signed char", VoxelType::Int8},
      {"uint16", VoxelType::UInt16},
      {"uint16_t", VoxelType::UInt16},
      {"ushort", VoxelType::UInt16},
      {"unsigned short", VoxelType::UInt16},
      {"unsigned short int", VoxelType::UInt16},
      {"int16", VoxelType::Int16},
      {"int16_t", VoxelType::Int16},
      {"short", VoxelType::Int16},
      {"short int", VoxelType::Int16},
      {"signed short", VoxelType::Int16},
      {"signed short int", VoxelType::Int16},
      {"uint32", VoxelType::UInt32},
      {"uint32_t", VoxelType::UInt32},
      {"uint", VoxelType::UInt32},
      {"unsigned int", VoxelType::UInt32},
      {"int32", VoxelType::Int32},
      {"int32_t", VoxelType::Int32},
      {"int", VoxelType::Int32},
      {"signed int", VoxelType::Int32},
      {"float32", VoxelType::Float32},
      {"float", VoxelType::Float32},
      {"float64", VoxelType::Float64},
      {"double", VoxelType::Float64},
  };
  for (const Alias& a : kAliases)
    if (folded == a.name) return a.type;
  return std::nullopt;
}

void VolumeView::validate() const {
  auto fail = [](const std::string& what) { throw Error(ErrorCode::InvalidArgument, "volume: " + what); };
  if (voxel_size(type) == 0) fail("invalid voxel type");
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    fail("dims must be positive, got " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
         std::to_string(dims[2]));
  // The byte count must fit too: every index computation is done in bytes somewhere.
  std::int64_t n = 0;
  if (__builtin_mul_overflow(dims[0], dims[1], &n) || __builtin_mul_overflow(n, dims[2], &n) ||
      __builtin_mul_overflow(n, static_cast<std::int64_t>(voxel_size(type)), &n))
    fail("voxel count overflows");
  if (const auto problem = placement_problem(dims, spacing, origin, direction)) fail(*problem);
  if (data == nullptr) fail("data is null");
}

namespace {

// Min and max of the finite values of p[0..n), in parallel. For floating types the
// accumulators start at (+inf, -inf) and non-finite values are skipped, so "no finite
// value" shows up as lo > hi.
template <class T>
std::array<double, 2> range_of(const T* p, std::size_t n) {
  using Limits = std::numeric_limits<T>;
  struct Range {
    T lo, hi;
  };
  constexpr bool kFloat = std::is_floating_point_v<T>;
  const Range empty{kFloat ? Limits::infinity() : Limits::max(),
                    kFloat ? -Limits::infinity() : Limits::lowest()};
  const Range r = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, std::size_t(1) << 16), empty,
      [p](const tbb::blocked_range<std::size_t>& b, Range acc) {
        T lo = acc.lo, hi = acc.hi;  // locals keep the loop vectorizable
        for (std::size_t i = b.begin(); i != b.end(); ++i) {
          const T v = p[i];
          if constexpr (kFloat) {
            if (!std::isfinite(v)) continue;
          }
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
        return Range{lo, hi};
      },
      [](Range a, Range b) {
        return Range{std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
      });
  if (r.lo > r.hi) return {std::nan(""), std::nan("")};
  return {static_cast<double>(r.lo), static_cast<double>(r.hi)};
}

}  // namespace

std::array<double, 2> value_range(const VolumeView& volume) {
  volume.validate();
  const auto n = static_cast<std::size_t>(volume.voxel_count());
  const void* d = volume.data;
  return with_voxel_type(volume.type, [&](auto tag) { return range_of(static_cast<decltype(tag)>(d), n); });
}

}  // namespace eg
