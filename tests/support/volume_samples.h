// Test volumes for the box-reading sources (tests/test_volume_source.cpp,
// tests/test_vdb_volume.cpp): random samples of every voxel type with NaNs and uniform
// regions, the same box cut from memory, and per-brick ranges by brute force.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "engine/brick_grid.h"
#include "edgegroups/edgegroups.h"
#include "engine/voxel_dispatch.h"

namespace eg::test {

inline constexpr VoxelType kEveryType[] = {VoxelType::UInt8,  VoxelType::Int8,  VoxelType::UInt16,
                                           VoxelType::Int16,  VoxelType::UInt32, VoxelType::Int32,
                                           VoxelType::Float32, VoxelType::Float64};

// Random values over the type's whole range (floats: random bits, so NaNs, infinities,
// -0.0 and denormals all occur, plus explicit NaNs), with a uniform 24x16x16 block of 7
// at the origin and a uniform slab of the type's maximum at the top in z.
inline std::string random_volume(const Dims& d, VoxelType type, unsigned seed = 1) {
  const std::size_t n = std::size_t(d[0] * d[1] * d[2]), vs = voxel_size(type);
  std::string bytes(n * vs, '\0');
  std::mt19937_64 rng(seed);
  with_voxel_type(type, [&](auto tag) {
    using T = voxel_of<decltype(tag)>;
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t bits = rng();
      T v;
      std::memcpy(&v, &bits, sizeof v);
      if constexpr (std::is_floating_point_v<T>) {
        if (i % 97 == 0) v = std::numeric_limits<T>::quiet_NaN();
        if (i % 89 == 0) v = T(-0.0);
        if (i % 3 == 0) v = T(double(rng() % 2000) / 8.0 - 100.0);  // ordinary values too
      }
      std::memcpy(&bytes[i * vs], &v, vs);
    }
    const T seven = T(7), top = std::numeric_limits<T>::max();
    for (std::int64_t z = 0; z < d[2]; ++z)
      for (std::int64_t y = 0; y < d[1]; ++y)
        for (std::int64_t x = 0; x < d[0]; ++x) {
          const std::size_t i = std::size_t((z * d[1] + y) * d[0] + x);
          if (x < 24 && y < 16 && z < 16) std::memcpy(&bytes[i * vs], &seven, vs);
          if (z >= d[2] - 9) std::memcpy(&bytes[i * vs], &top, vs);
        }
  });
  return bytes;
}

// The box [lo, hi] of an x-fastest volume.
inline std::string box_of(const std::string& bytes, const Dims& d, VoxelType type, const Dims& lo, const Dims& hi) {
  const std::size_t vs = voxel_size(type), row = std::size_t(hi[0] - lo[0] + 1) * vs;
  std::string out;
  for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y) out.append(bytes, std::size_t((z * d[1] + y) * d[0] + lo[0]) * vs, row);
  return out;
}

inline std::string as_string(const Buffer<unsigned char>& b) { return std::string(b.begin(), b.end()); }

// Random boxes inside d read from `source` equal the same boxes of `bytes`.
inline void expect_boxes_match(const VolumeSource& source, const std::string& bytes, int count, unsigned seed = 3) {
  const Dims& d = source.info().dims;
  std::mt19937 rng(seed);
  Buffer<unsigned char> out;
  for (int i = 0; i < count; ++i) {
    Dims lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::int64_t(rng() % std::uint64_t(d[a]));
      hi[a] = lo[a] + std::int64_t(rng() % std::uint64_t(d[a] - lo[a]));
    }
    source.read_box(lo, hi, out);
    ASSERT_TRUE(as_string(out) == box_of(bytes, d, source.info().type, lo, hi))
        << "box " << lo[0] << "," << lo[1] << "," << lo[2] << " - " << hi[0] << "," << hi[1] << "," << hi[2];
  }
  source.read_box({0, 0, 0}, {d[0] - 1, d[1] - 1, d[2] - 1}, out);
  ASSERT_TRUE(as_string(out) == bytes) << "the whole volume";
}

// [min, max] of the non-NaN samples of every BrickGrid box, by brute force.
inline BrickRanges brute_force_ranges(const std::string& bytes, const Dims& d, VoxelType type, std::int64_t brick) {
  const BrickGrid grid(d, brick);
  BrickRanges r;
  r.brick = brick;
  r.counts = grid.counts();
  with_voxel_type(type, [&](auto tag) {
    using T = voxel_of<decltype(tag)>;
    for (std::int64_t b = 0; b < grid.size(); ++b) {
      const BrickBox box = grid.box(b);
      double lo = std::nan(""), hi = std::nan("");
      for (std::int64_t z = box.lo[2]; z <= box.hi[2]; ++z)
        for (std::int64_t y = box.lo[1]; y <= box.hi[1]; ++y)
          for (std::int64_t x = box.lo[0]; x <= box.hi[0]; ++x) {
            T v;
            std::memcpy(&v, &bytes[std::size_t((z * d[1] + y) * d[0] + x) * sizeof(T)], sizeof v);
            const double x_ = double(v);
            if (std::isnan(x_)) continue;  // infinities count, as in accel/brick_ranges.cpp
            if (std::isnan(lo) || x_ < lo) lo = x_;
            if (std::isnan(hi) || x_ > hi) hi = x_;
          }
      r.min.push_back(lo);
      r.max.push_back(hi);
    }
  });
  return r;
}

// Ranges equal, NaN equal to NaN.
inline void expect_same_ranges(const BrickRanges& a, const BrickRanges& b) {
  ASSERT_EQ(a.brick, b.brick);
  ASSERT_EQ(a.counts, b.counts);
  ASSERT_EQ(a.min.size(), b.min.size());
  for (std::size_t i = 0; i < a.min.size(); ++i) {
    EXPECT_TRUE(a.min[i] == b.min[i] || (std::isnan(a.min[i]) && std::isnan(b.min[i]))) << "brick " << i;
    EXPECT_TRUE(a.max[i] == b.max[i] || (std::isnan(a.max[i]) && std::isnan(b.max[i]))) << "brick " << i;
  }
}

}  // namespace eg::test
