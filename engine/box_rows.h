// The per-row bookkeeping of the Marching Cubes kernel over one box of samples
// (engine/marching_cubes.cpp): every sample's state as bits, and per x-row its trim range,
// its active edges and triangles, and the first vertex and triangle of its work. The
// kernel fills it in passes 1 to 3; afterwards it still tells where any cell's vertices
// and triangles are (engine/cell_locator.h), so the repair pass needs no key per vertex
// or per triangle.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <tuple>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "edgegroups/edgegroups.h"
#include "engine/bit_count.h"

namespace eg {

// Sample states. An edge is active exactly when the xor of its end states is 1.
enum : std::uint8_t { kAbove = 0, kBelow = 1, kNaN = 2 };

inline bool active(std::uint8_t a, std::uint8_t b) { return (a ^ b) == 1; }

struct RowInfo {
  std::int32_t lo = 0;  // points [0, lo] of the row share the state of point 0
  std::int32_t hi = 0;  // points [hi, X-1] share the state of point X-1
  std::uint8_t first = 0, last = 0;  // states of points 0 and X-1
  bool has_nan = false;
  std::uint32_t nx = 0, ny = 0, nz = 0;  // active edges whose lower end is in this row
  std::uint32_t triangles = 0;           // triangles of the cell row starting here
};

// kSpread[m]: the 8 bits of m as 8 bytes of 0 or 1 (little-endian byte k = bit k).
constexpr std::array<std::uint64_t, 256> make_spread() {
  std::array<std::uint64_t, 256> t{};
  for (int m = 0; m < 256; ++m)
    for (int k = 0; k < 8; ++k) t[std::size_t(m)] |= std::uint64_t((m >> k) & 1) << (8 * k);
  return t;
}
inline constexpr std::array<std::uint64_t, 256> kSpread = make_spread();

// Bit 0 and bit 1 of 16 state bytes as two 16-bit masks.
inline std::pair<std::uint32_t, std::uint32_t> pack16(const std::uint8_t* s) {
#if defined(__SSE2__)
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s));
  return {std::uint32_t(_mm_movemask_epi8(_mm_slli_epi16(v, 7))), std::uint32_t(_mm_movemask_epi8(_mm_slli_epi16(v, 6)))};
#else
  std::uint32_t lo = 0, hi = 0;
  for (int j = 0; j < 16; ++j) lo |= std::uint32_t(s[j] & 1) << j, hi |= std::uint32_t((s[j] >> 1) & 1) << j;
  return {lo, hi};
#endif
}

// The sample states of the whole box, kept from pass 1 as bits (2 bits per sample: below,
// NaN), so the later passes never read the voxels again to classify them: a fraction of
// the volume's bytes for 8-bit data, a sixteenth for float32.
class StateBits {
 public:
  void resize(std::int64_t rows, std::int64_t X, bool with_nan) {
    words_ = std::size_t((X + 63) / 64);
    below_.resize(std::size_t(rows) * words_);
    if (with_nan) nan_.resize(std::size_t(rows) * words_);
  }
  // Packs the byte states s[0, X) (kAbove, kBelow, kNaN) of a row; s must be readable to
  // a multiple of 16 bytes.
  void store(std::int64_t row, const std::uint8_t* s, std::int64_t X) {
    std::uint64_t* b = below_.data() + std::size_t(row) * words_;
    std::uint64_t* n = nan_.empty() ? nullptr : nan_.data() + std::size_t(row) * words_;
    for (std::size_t w = 0; w < words_; ++w) {
      std::uint64_t below = 0, nan = 0;
      for (int part = 0; part < 4; ++part) {
        const auto [lo, hi] = pack16(s + 64 * w + 16 * std::size_t(part));
        below |= std::uint64_t(lo) << (16 * part);
        nan |= std::uint64_t(hi) << (16 * part);
      }
      const std::int64_t valid = X - std::int64_t(w) * 64;  // bits past the row's end are 0
      if (valid < 64) {
        const std::uint64_t keep = (std::uint64_t(1) << valid) - 1;
        below &= keep, nan &= keep;
      }
      b[w] = below;
      if (n) n[w] = nan;
    }
  }

  // x positions of the active x-edges (x, x+1) with lo <= x < hi of a row, ascending.
  std::size_t active_x(std::int64_t row, std::int64_t lo, std::int64_t hi, std::int32_t* out) const {
    const std::uint64_t* b = below_.data() + std::size_t(row) * words_;
    const std::uint64_t* n = nan_.empty() ? nullptr : nan_.data() + std::size_t(row) * words_;
    auto next = [&](const std::uint64_t* v, std::size_t w) { return w + 1 < words_ ? v[w + 1] << 63 : 0; };
    std::size_t count = 0;
    for (std::size_t w = std::size_t(lo >> 6); w <= std::size_t((hi - 1) >> 6) && lo < hi; ++w) {
      std::uint64_t a = b[w] ^ ((b[w] >> 1) | next(b, w));
      if (n) a &= ~(n[w] | (n[w] >> 1) | next(n, w));
      a &= range_mask(w, lo, hi);
      for (; a; a &= a - 1) out[count++] = std::int32_t(64 * w + std::size_t(__builtin_ctzll(a)));
    }
    return count;
  }
  // x positions in [first, last] where rows ra and rb differ in state and neither is NaN
  // (the active edges between the two rows), ascending.
  std::size_t active_between(std::int64_t ra, std::int64_t rb, std::int64_t first, std::int64_t last,
                             std::int32_t* out) const {
    const std::uint64_t* a0 = below_.data() + std::size_t(ra) * words_;
    const std::uint64_t* b0 = below_.data() + std::size_t(rb) * words_;
    const std::uint64_t* an = nan_.empty() ? nullptr : nan_.data() + std::size_t(ra) * words_;
    const std::uint64_t* bn = nan_.empty() ? nullptr : nan_.data() + std::size_t(rb) * words_;
    std::size_t count = 0;
    for (std::size_t w = std::size_t(first >> 6); w <= std::size_t(last >> 6) && first <= last; ++w) {
      std::uint64_t a = a0[w] ^ b0[w];
      if (an) a &= ~(an[w] | bn[w]);
      a &= range_mask(w, first, last + 1);
      for (; a; a &= a - 1) out[count++] = std::int32_t(64 * w + std::size_t(__builtin_ctzll(a)));
    }
    return count;
  }

  // How many active x-edges start in [lo, x) of a row (the rank of the x-edge at x).
  std::uint32_t count_x(std::int64_t row, std::int64_t lo, std::int64_t x) const {
    const std::uint64_t* b = below_.data() + std::size_t(row) * words_;
    const std::uint64_t* n = nan_.empty() ? nullptr : nan_.data() + std::size_t(row) * words_;
    auto next = [&](const std::uint64_t* v, std::size_t w) { return w + 1 < words_ ? v[w + 1] << 63 : 0; };
    std::uint32_t count = 0;
    for (std::size_t w = std::size_t(lo >> 6); w <= std::size_t((x - 1) >> 6) && lo < x; ++w) {
      std::uint64_t a = b[w] ^ ((b[w] >> 1) | next(b, w));
      if (n) a &= ~(n[w] | (n[w] >> 1) | next(n, w));
      count += std::uint32_t(bit_count(a & range_mask(w, lo, x)));
    }
    return count;
  }
  // How many active edges between rows ra and rb lie at [first, x) (the rank at x).
  std::uint32_t count_between(std::int64_t ra, std::int64_t rb, std::int64_t first, std::int64_t x) const {
    const std::uint64_t* a0 = below_.data() + std::size_t(ra) * words_;
    const std::uint64_t* b0 = below_.data() + std::size_t(rb) * words_;
    const std::uint64_t* an = nan_.empty() ? nullptr : nan_.data() + std::size_t(ra) * words_;
    const std::uint64_t* bn = nan_.empty() ? nullptr : nan_.data() + std::size_t(rb) * words_;
    std::uint32_t count = 0;
    for (std::size_t w = std::size_t(first >> 6); w <= std::size_t((x - 1) >> 6) && first < x; ++w) {
      std::uint64_t a = a0[w] ^ b0[w];
      if (an) a &= ~(an[w] | bn[w]);
      count += std::uint32_t(bit_count(a & range_mask(w, first, x)));
    }
    return count;
  }
  // Whether the state bits of the edge between samples x of rows ra and rb (or x, x+1 of
  // one row when ra == rb) make it active.
  bool active_at(std::int64_t ra, std::int64_t xa, std::int64_t rb, std::int64_t xb) const {
    auto bit = [&](const Buffer<std::uint64_t>& v, std::int64_t row, std::int64_t x) {
      return (v[std::size_t(row) * words_ + std::size_t(x >> 6)] >> (x & 63)) & 1;
    };
    if (!nan_.empty() && (bit(nan_, ra, xa) | bit(nan_, rb, xb))) return false;
    return bit(below_, ra, xa) != bit(below_, rb, xb);
  }

  // The below bit of sample x of a row.
  bool below(std::int64_t row, std::int64_t x) const {
    return (below_[std::size_t(row) * words_ + std::size_t(x >> 6)] >> (x & 63)) & 1;
  }

  // The byte states of samples [first, last] of a row into out[first..last].
  void expand(std::int64_t row, std::int64_t first, std::int64_t last, bool nan, std::uint8_t* out) const {
    const std::uint64_t* b = below_.data() + std::size_t(row) * words_;
    const std::uint64_t* n = nan && !nan_.empty() ? nan_.data() + std::size_t(row) * words_ : nullptr;
    std::int64_t x = first & ~std::int64_t(7);  // whole bytes of bits
    for (; x <= last; x += 8) {
      const std::size_t w = std::size_t(x >> 6), shift = std::size_t(x & 63);
      std::uint64_t bytes = kSpread[(b[w] >> shift) & 0xff];
      if (n) bytes |= kSpread[(n[w] >> shift) & 0xff] << 1;
      std::memcpy(out + x, &bytes, 8);  // out has room for the whole last byte of bits
    }
  }

 private:
  // The bits of word w that stand for x in [lo, hi).
  static std::uint64_t range_mask(std::size_t w, std::int64_t lo, std::int64_t hi) {
    const std::int64_t base = std::int64_t(64 * w);
    const std::int64_t from = std::max<std::int64_t>(0, lo - base), to = std::min<std::int64_t>(64, hi - base);
    if (from >= to) return 0;
    const std::uint64_t upto = to == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << to) - 1;
    return upto & ~((std::uint64_t(1) << from) - 1);
  }
  std::size_t words_ = 0;
  Buffer<std::uint64_t> below_, nan_;
};

// The sample rows a cell row's work touches: row r itself, (y+1), (z+1), (y+1, z+1)
// where they exist, and the span of x outside which they are constant and pairwise equal
// (so no edge between them, and no cell on them, is active there).
struct Neighbourhood {
  std::array<std::int64_t, 4> rows{};
  bool has_y = false, has_z = false;
  std::int64_t first = 0, last = -1;  // span, inclusive
};

// The bookkeeping of one box of X x Y x Z samples (rows r = y + Y z).
struct BoxRows {
  std::int64_t X = 0, Y = 0, Z = 0;
  Buffer<RowInfo> rows;
  StateBits bits;
  Buffer<std::uint64_t> vertex_base, triangle_base;  // per row: its first vertex and triangle

  // Whether any sample of the box is NaN (then some vertices may have no triangle:
  // compact_unreferenced, engine/marching_cubes.h).
  bool any_nan() const {
    for (const RowInfo& r : rows)
      if (r.has_nan) return true;
    return false;
  }

  Neighbourhood neighbourhood(std::int64_t r) const {
    Neighbourhood n;
    const std::int64_t y = r % Y, z = r / Y;
    n.has_y = y + 1 < Y;
    n.has_z = z + 1 < Z;
    n.rows = {r, r + 1, r + Y, r + Y + 1};
    std::int64_t first = X - 1, last = 0;
    const RowInfo& r0 = rows[std::size_t(r)];
    bool first_differs = false, last_differs = false;
    for (int k = 0; k < 4; ++k) {
      if (!((k & 1 ? n.has_y : true) && (k & 2 ? n.has_z : true))) continue;
      const RowInfo& ri = rows[std::size_t(n.rows[std::size_t(k)])];
      first = std::min<std::int64_t>(first, ri.lo);
      last = std::max<std::int64_t>(last, ri.hi);
      first_differs |= ri.first != r0.first;
      last_differs |= ri.last != r0.last;
    }
    n.first = first_differs ? 0 : first;
    n.last = last_differs ? X - 1 : last;
    return n;
  }

  // The byte states of the neighbourhood's rows over its span into states[0..3].
  void load_states(const Neighbourhood& n, std::uint8_t* const states[4]) const {
    if (n.first > n.last) return;
    for (int k = 0; k < 4; ++k)
      if ((k & 1 ? n.has_y : true) && (k & 2 ? n.has_z : true))
        bits.expand(n.rows[std::size_t(k)], n.first, n.last, rows[std::size_t(n.rows[std::size_t(k)])].has_nan,
                    states[k]);
  }

  bool any_nan(const Neighbourhood& n) const {
    for (int k = 0; k < 4; ++k)
      if ((k & 1 ? n.has_y : true) && (k & 2 ? n.has_z : true) && rows[std::size_t(n.rows[std::size_t(k)])].has_nan)
        return true;
    return false;
  }

  // Cases of the cells [first, last) of the neighbourhood's cell row (cells touching a
  // NaN get 0), from its loaded states.
  void cell_cases(const Neighbourhood& n, const std::uint8_t* const s[4], std::uint8_t* c) const {
    // Corner numbering of engine/cube.h: 0 (x,y,z) 1 (x+1,y,z) 2 (x+1,y+1,z) 3 (x,y+1,z), 4-7 at z+1.
    const std::uint8_t *s0 = s[0], *s1 = s[1], *s2 = s[2], *s3 = s[3];
    for (std::int64_t x = n.first; x < n.last; ++x)
      c[x] = std::uint8_t(s0[x] | (s0[x + 1] << 1) | (s1[x + 1] << 2) | (s1[x] << 3) | (s2[x] << 4) | (s2[x + 1] << 5) |
                          (s3[x + 1] << 6) | (s3[x] << 7));
    if (!any_nan(n)) return;
    for (std::int64_t x = n.first; x < n.last; ++x)
      if ((s0[x] | s0[x + 1] | s1[x] | s1[x + 1] | s2[x] | s2[x + 1] | s3[x] | s3[x + 1]) & kNaN) c[x] = 0;
  }

  std::uint64_t x_base(std::int64_t row) const { return vertex_base[std::size_t(row)]; }
  std::uint64_t y_base(std::int64_t row) const { return x_base(row) + rows[std::size_t(row)].nx; }
  std::uint64_t z_base(std::int64_t row) const { return y_base(row) + rows[std::size_t(row)].ny; }
};

}  // namespace eg
