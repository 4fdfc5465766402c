// The number of set bits of a 64-bit word, inline. __builtin_popcountll is a call into
// libgcc (__popcountdi2) in a build for baseline x86-64 (no POPCNT instruction assumed),
// 1 % of an out-of-core extraction (`perf`: the tile decoder counts every leaf's mask);
// this is the same bit-parallel sum without the call.
#pragma once

#include <cstdint>

namespace eg {

inline int bit_count(std::uint64_t x) noexcept {
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return int((x * 0x0101010101010101ull) >> 56);
}

}  // namespace eg
