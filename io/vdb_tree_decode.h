// A scalar grid's tree decoded from its bytes straight into a dense box, for the tiled
// source (io/vdb_tiled_source.cpp), instead of OpenVDB building the tree (a node and a
// buffer allocated per leaf, its topology walked twice, freed after) and copy_box
// reading it back. It reads what OpenVDB 10 reads (tree::RootNode, InternalNode and
// LeafNode readTopology and readBuffers, io::readCompressedValues) and gives the same
// values: every tile and leaf value, inactive ones included, the background where the
// tree has nothing. Only for bytes io/vdb_validate.h's check_grid accepted, and not for
// half floats; anything it does not expect makes it return false (the caller then reads
// the grid with OpenVDB). Includes OpenVDB (vdb_box_copy.h): only for io/vdb_*.cpp.
#pragma once

#include <blosc.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

#include "engine/bit_count.h"
#include "io/vdb_box_copy.h"

namespace eg::io::vdb {

// OpenVDB's io::COMPRESS_* flags.
inline constexpr std::uint32_t kDecodeZip = 1, kDecodeActiveMask = 2, kDecodeBlosc = 4;

// `bytes`: a grid's topology and buffers (from where OpenVDB's readTopology starts to the
// grid's end), `compression` its flags, V its value type. The box [lo, hi] (grid indices,
// inclusive) goes into out as copy_box writes it.
template <class V, class T>
class TreeDecoder {
 public:
  TreeDecoder(std::string_view bytes, std::uint32_t compression, const Coord& lo, const Coord& hi, T* out,
              std::int64_t row, std::int64_t slice)
      : p_(bytes.data()), end_(bytes.data() + bytes.size()), compression_(compression), lo_(lo), hi_(hi), out_(out),
        row_(row), slice_(slice) {}

  bool run() {
    std::int32_t buffers = 0;
    if (!get(buffers) || buffers != 1 || !get(background_)) return false;
    fill_cube(lo_, std::max({hi_.x() - lo_.x(), hi_.y() - lo_.y(), hi_.z() - lo_.z()}) + 1, voxel_value<T>(background_),
              lo_, hi_, out_, row_, slice_);
    std::uint32_t tiles = 0, children = 0;
    if (!get(tiles) || !get(children)) return false;
    for (std::uint32_t i = 0; i < tiles; ++i) {
      Coord o;
      V v;
      std::uint8_t active;
      if (!get_coord(o) || !get(v) || !get(active)) return false;
      tile(o, 4096, v);
    }
    for (std::uint32_t i = 0; i < children; ++i) {
      Coord o;
      if (!get_coord(o) || !internal(5, o)) return false;
    }
    std::vector<V> values(512);
    for (const Leaf& leaf : leaves_) {
      if (!skip(64) || !read_values(512, leaf.mask, values.data())) return false;  // the topology's mask is used
      if (overlaps(leaf.origin, 8))
        copy_leaf(values.data(), leaf.origin.x(), leaf.origin.y(), leaf.origin.z(), lo_, hi_, out_, row_, slice_);
    }
    return p_ == end_;
  }

 private:
  struct Leaf {
    Coord origin;
    std::uint64_t mask[8];
  };

  template <class X>
  bool get(X& x) {
    if (std::size_t(end_ - p_) < sizeof(X)) return false;
    std::memcpy(&x, p_, sizeof(X));
    p_ += sizeof(X);
    return true;
  }
  bool get_coord(Coord& c) {
    std::int32_t v[3];
    if (!get(v)) return false;
    c = Coord(v[0], v[1], v[2]);
    return true;
  }
  bool skip(std::size_t n) {
    if (std::size_t(end_ - p_) < n) return false;
    p_ += n;
    return true;
  }
  bool words(std::uint64_t* w, std::size_t n) {
    if (std::size_t(end_ - p_) < 8 * n) return false;
    std::memcpy(w, p_, 8 * n);
    p_ += 8 * n;
    return true;
  }
  static bool on(const std::uint64_t* w, std::size_t i) { return (w[i >> 6] >> (i & 63)) & 1u; }

  bool overlaps(const Coord& c, std::int64_t edge) const {
    for (int a = 0; a < 3; ++a)
      if (std::int64_t(c[a]) + edge - 1 < lo_[a] || c[a] > hi_[a]) return false;
    return true;
  }
  void tile(const Coord& c, std::int64_t edge, V v) {
    if (!overlaps(c, edge)) return;
    // The cube clipped to the box first: fill_cube takes an int edge.
    Coord a, b;
    for (int i = 0; i < 3; ++i) {
      a[i] = int(std::max<std::int64_t>(c[i], lo_[i]));
      b[i] = int(std::min<std::int64_t>(std::int64_t(c[i]) + edge - 1, hi_[i]));
    }
    const T t = voxel_value<T>(v);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y) {
        T* o = out_ + (z - lo_.z()) * slice_ + (y - lo_.y()) * row_ - lo_.x();
        std::fill(o + a.x(), o + b.x() + 1, t);
      }
  }

  // InternalNode<_, log2>::readTopology at origin: masks, values, then the children.
  bool internal(int log2, const Coord& origin) {
    const std::size_t slots = std::size_t(1) << (3 * log2);
    const int child_log2 = log2 == 5 ? 7 : 3;  // a child's extent
    const int dim = 1 << log2;
    // Reused per level: an InternalNode<5>'s 32768 values were a fresh 128 KB per grid.
    Level& level = levels_[log2 == 5 ? 0 : 1];
    level.child.resize(slots / 64);
    level.active.resize(slots / 64);
    level.values.resize(slots);
    if (!words(level.child.data(), level.child.size()) || !words(level.active.data(), level.active.size()) ||
        !read_values(slots, level.active.data(), level.values.data()))
      return false;
    const auto at = [&](std::size_t i) {
      return Coord(origin.x() + int((i >> (2 * log2)) << child_log2),
                   origin.y() + int(((i >> log2) & std::size_t(dim - 1)) << child_log2),
                   origin.z() + int((i & std::size_t(dim - 1)) << child_log2));
    };
    // The tiles: only the slots whose cube meets the box.
    int first[3], last[3];
    for (int a = 0; a < 3; ++a) {
      first[a] = int(std::max<std::int64_t>(0, (std::int64_t(lo_[a]) - origin[a]) >> child_log2));
      last[a] = int(std::min<std::int64_t>(dim - 1, (std::int64_t(hi_[a]) - origin[a]) >> child_log2));
    }
    for (int x = first[0]; x <= last[0]; ++x)
      for (int y = first[1]; y <= last[1]; ++y)
        for (int z = first[2]; z <= last[2]; ++z) {
          const std::size_t i = (std::size_t(x) << (2 * log2)) | (std::size_t(y) << log2) | std::size_t(z);
          if (!on(level.child.data(), i)) tile(at(i), std::int64_t(1) << child_log2, level.values[i]);
        }
    // The children, in slot order (the order of their buffers). A copy of the mask: a
    // child InternalNode<4> reuses its level, not this one, but leaves_ may grow.
    const std::vector<std::uint64_t> children = level.child;
    for (std::size_t w = 0; w < children.size(); ++w)
      for (std::uint64_t bits = children[w]; bits; bits &= bits - 1) {
        const std::size_t i = 64 * w + std::size_t(__builtin_ctzll(bits));
        if (log2 == 5) {
          if (!internal(4, at(i))) return false;
        } else {
          Leaf leaf{at(i), {}};
          if (!words(leaf.mask, 8)) return false;
          leaves_.push_back(leaf);
        }
      }
    return true;
  }

  // io::readCompressedValues of `count` values with value mask `mask` into out.
  bool read_values(std::size_t count, const std::uint64_t* mask, V* out) {
    std::int8_t flag = 0;
    if (!get(flag) || flag < 0 || flag > 6) return false;
    constexpr std::int8_t kAllValues = 6;
    V inactive0 = flag == 0 ? background_ : V(-background_), inactive1 = background_;
    if ((flag == 2 || flag == 4 || flag == 5) && !get(inactive0)) return false;
    if (flag == 5 && !get(inactive1)) return false;
    std::vector<std::uint64_t> selection(count / 64, 0);
    if ((flag == 3 || flag == 4 || flag == 5) && !words(selection.data(), selection.size())) return false;
    std::size_t stored = count;
    if ((compression_ & kDecodeActiveMask) && flag != kAllValues) {
      stored = 0;
      for (std::size_t w = 0; w < count / 64; ++w) stored += std::size_t(bit_count(mask[w]));
    }
    if (stored == count) return read_data(out, count);
    temp_.resize(stored);
    if (!read_data(temp_.data(), stored)) return false;
    for (std::size_t i = 0, t = 0; i < count; ++i)
      out[i] = on(mask, i) ? temp_[t++] : on(selection.data(), i) ? inactive1 : inactive0;
    return true;
  }

  // io::readData of n values: a framed chunk (blosc or zlib) or the bytes.
  bool read_data(V* out, std::size_t n) {
    const std::size_t bytes = n * sizeof(V);
    if (!(compression_ & (kDecodeBlosc | kDecodeZip))) {
      if (std::size_t(end_ - p_) < bytes) return false;
      if (bytes) std::memcpy(out, p_, bytes);  // out may be null for no values
      p_ += bytes;
      return true;
    }
    std::int64_t stored = 0;
    if (!get(stored)) return false;
    if (stored <= 0) {  // kept uncompressed
      if (std::uint64_t(-stored) != bytes || std::size_t(end_ - p_) < bytes) return false;
      if (bytes) std::memcpy(out, p_, bytes);
      p_ += bytes;
      return true;
    }
    if (std::uint64_t(stored) > std::uint64_t(end_ - p_)) return false;
    if (compression_ & kDecodeBlosc) {
      std::size_t nbytes = 0, cbytes = 0, blocksize = 0;
      if (stored < BLOSC_MIN_HEADER_LENGTH) return false;
      blosc_cbuffer_sizes(p_, &nbytes, &cbytes, &blocksize);
      char none;  // a chunk of no values (an internal node without active tiles) decodes to nothing
      if (nbytes != bytes || cbytes != std::size_t(stored) ||
          blosc_decompress_ctx(p_, bytes ? static_cast<void*>(out) : &none, bytes, 1) != int(bytes))
        return false;
    } else if (bytes > 0) {
      uLongf got = uLongf(bytes);
      if (uncompress(reinterpret_cast<Bytef*>(out), &got, reinterpret_cast<const Bytef*>(p_), uLong(stored)) != Z_OK ||
          got != bytes)
        return false;
    }
    p_ += stored;
    return true;
  }

  const char* p_;
  const char* end_;
  std::uint32_t compression_;
  Coord lo_, hi_;
  T* out_;
  std::int64_t row_, slice_;
  V background_{};
  std::vector<Leaf> leaves_;
  std::vector<V> temp_;
  struct Level {
    std::vector<std::uint64_t> child, active;
    std::vector<V> values;
  };
  Level levels_[2];  // InternalNode<5>, InternalNode<4>
};

}  // namespace eg::io::vdb
