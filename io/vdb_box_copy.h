// A box of samples copied out of an OpenVDB scalar grid, for both .vdb sources
// (io/vdb_tiled_source.cpp, io/vdb_plain_source.cpp). Includes OpenVDB: only for
// io/vdb_*.cpp.
#pragma once

#include <openvdb/openvdb.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "edgegroups/edgegroups.h"

namespace eg::io::vdb {

using openvdb::Coord;

// A grid value as voxel type T. A converted file holds exact values of T, but a corrupt
// one may hold anything: a float outside an integer type's range (or NaN) is clamped
// to it, since converting it would be undefined behaviour.
template <class T, class S>
inline T voxel_value(S v) {
  if constexpr (std::is_integral_v<T> && std::is_floating_point_v<S>) {
    constexpr S lo = S(std::numeric_limits<T>::min()), hi = S(std::numeric_limits<T>::max());
    return !(v >= lo) ? std::numeric_limits<T>::min() : v >= hi ? std::numeric_limits<T>::max() : static_cast<T>(v);
  } else {
    return static_cast<T>(v);
  }
}

// voxel_value of 8 contiguous values. For floats into 8- and 16-bit integers, in SIMD
// registers with SSE2 (x86-64's baseline): the scalar clamp's branches made copy_box a
// tenth of a plain extraction from .vdb. The same results: maxps(v, lo) is lo for NaN.
template <class T, class S>
inline void voxel_values8(const S* in, T* out) {
#if defined(__SSE2__)
  if constexpr (std::is_same_v<S, float> && std::is_integral_v<T> && sizeof(T) < 4) {
    const __m128 lo = _mm_set1_ps(float(std::numeric_limits<T>::min()));
    const __m128 hi = _mm_set1_ps(float(std::numeric_limits<T>::max()));
    alignas(16) std::int32_t v[8];
    for (int h = 0; h < 2; ++h) {
      const __m128 x = _mm_min_ps(_mm_max_ps(_mm_loadu_ps(in + 4 * h), lo), hi);
      _mm_store_si128(reinterpret_cast<__m128i*>(v + 4 * h), _mm_cvttps_epi32(x));
    }
    for (int z = 0; z < 8; ++z) out[z] = static_cast<T>(v[z]);
    return;
  }
#endif
  for (int z = 0; z < 8; ++z) out[z] = voxel_value<T>(in[z]);
}

// The part of the 8^3 block at (bx, by, bz) (leaf values d, VDB's z-fastest order) that
// lies in the box [lo, hi] (inclusive, grid indices) into out, the box's samples (x
// fastest, rows of `row` samples, slices of `slice`): a transpose.
template <class T, class S>
inline void copy_leaf(const S* d, int bx, int by, int bz, const Coord& lo, const Coord& hi, T* out, std::int64_t row,
                      std::int64_t slice) {
  const int x0 = std::max(bx, lo.x()), x1 = std::min(bx + 7, hi.x());
  const int y0 = std::max(by, lo.y()), y1 = std::min(by + 7, hi.y());
  const int z0 = std::max(bz, lo.z()), z1 = std::min(bz + 7, hi.z());
  if (x1 - x0 == 7 && y1 - y0 == 7 && z1 - z0 == 7) {  // the whole leaf: fixed bounds unroll
    T* o = out + (bz - lo.z()) * slice + (by - lo.y()) * row + (bx - lo.x());
#if defined(__SSE2__)
    if constexpr (std::is_same_v<S, float> && std::is_same_v<T, std::uint8_t>) {
      // Bytes from floats (the clamp and truncation of voxel_value, NaN to 0), an 8 x 8
      // transpose per y in registers, one 8-byte store per row of x: 64 stores a leaf
      // instead of 512 single bytes (copy_leaf was 5 % of a plain extraction from .vdb).
      const __m128 zero = _mm_setzero_ps(), top = _mm_set1_ps(255.0f);
      auto bytes8 = [&](const float* in) {  // 8 values into the low 8 bytes
        const __m128i a = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(_mm_loadu_ps(in), zero), top));
        const __m128i b = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(_mm_loadu_ps(in + 4), zero), top));
        return _mm_packus_epi16(_mm_packs_epi32(a, b), _mm_setzero_si128());
      };
      for (int y = 0; y < 8; ++y) {
        __m128i c[8];  // c[x]: the z column at (x, y), z in bytes 0..7
        for (int x = 0; x < 8; ++x) c[x] = bytes8(d + (x << 6) + (y << 3));
        const __m128i t0 = _mm_unpacklo_epi8(c[0], c[1]), t1 = _mm_unpacklo_epi8(c[2], c[3]);
        const __m128i t2 = _mm_unpacklo_epi8(c[4], c[5]), t3 = _mm_unpacklo_epi8(c[6], c[7]);
        const __m128i u0 = _mm_unpacklo_epi16(t0, t1), u1 = _mm_unpackhi_epi16(t0, t1);
        const __m128i u2 = _mm_unpacklo_epi16(t2, t3), u3 = _mm_unpackhi_epi16(t2, t3);
        // rows[k]: x = 0..7 at z = 2k (low 8 bytes) and 2k + 1 (high 8 bytes)
        const __m128i rows[4] = {_mm_unpacklo_epi32(u0, u2), _mm_unpackhi_epi32(u0, u2), _mm_unpacklo_epi32(u1, u3),
                                 _mm_unpackhi_epi32(u1, u3)};
        T* line = o + y * row;
        for (int k = 0; k < 4; ++k) {
          _mm_storel_epi64(reinterpret_cast<__m128i*>(line + 2 * k * slice), rows[k]);
          _mm_storel_epi64(reinterpret_cast<__m128i*>(line + (2 * k + 1) * slice), _mm_unpackhi_epi64(rows[k], rows[k]));
        }
      }
      return;
    }
#endif
    // Read in storage order (z fastest: 8 contiguous values convert together) and
    // scatter to the 8 slices.
    for (int x = 0; x < 8; ++x)
      for (int y = 0; y < 8; ++y) {
        const S* column = d + (x << 6) + (y << 3);
        T converted[8];
        voxel_values8(column, converted);
        T* line = o + y * row + x;
        for (int z = 0; z < 8; ++z) line[z * slice] = converted[z];
      }
    return;
  }
  for (int z = z0; z <= z1; ++z)
    for (int y = y0; y <= y1; ++y) {
      T* o = out + (z - lo.z()) * slice + (y - lo.y()) * row - lo.x();
      for (int x = x0; x <= x1; ++x) o[x] = voxel_value<T>(d[((x & 7) << 6) | ((y & 7) << 3) | (z & 7)]);
    }
}

// The part of the cube [c, c + edge) that lies in the box [lo, hi] set to v in out (as
// copy_leaf).
template <class T>
inline void fill_cube(const Coord& c, int edge, T v, const Coord& lo, const Coord& hi, T* out, std::int64_t row,
                      std::int64_t slice) {
  const int x0 = std::max(c.x(), lo.x()), x1 = std::min(c.x() + edge - 1, hi.x());
  const int y0 = std::max(c.y(), lo.y()), y1 = std::min(c.y() + edge - 1, hi.y());
  const int z0 = std::max(c.z(), lo.z()), z1 = std::min(c.z() + edge - 1, hi.z());
  for (int z = z0; z <= z1; ++z)
    for (int y = y0; y <= y1; ++y) {
      T* o = out + (z - lo.z()) * slice + (y - lo.y()) * row - lo.x();
      std::fill(o + x0, o + x1 + 1, v);
    }
}

// Copies the index box [lo, lo + n) of `grid` into out (x fastest, rows of `row`
// samples, slices of `slice` samples): leaf buffers where there are leaves (VDB leaves
// are z fastest: a transpose), the tile or background value elsewhere.
template <class GridT, class T>
inline void copy_box(const GridT& grid, const Coord& lo, const Dims& n, T* out, std::int64_t row, std::int64_t slice) {
  auto acc = grid.getConstAccessor();
  const Coord hi(lo.x() + int(n[0]) - 1, lo.y() + int(n[1]) - 1, lo.z() + int(n[2]) - 1);
  for (int bz = lo.z() & ~7; bz <= hi.z(); bz += 8)
    for (int by = lo.y() & ~7; by <= hi.y(); by += 8)
      for (int bx = lo.x() & ~7; bx <= hi.x(); bx += 8) {
        const Coord block(bx, by, bz);
        if (const auto* leaf = acc.probeConstLeaf(block))
          copy_leaf(leaf->buffer().data(), bx, by, bz, lo, hi, out, row, slice);
        else
          fill_cube(block, 8, voxel_value<T>(acc.getValue(block)), lo, hi, out, row, slice);
      }
}

}  // namespace eg::io::vdb
