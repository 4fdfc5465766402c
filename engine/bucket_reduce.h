// Grouping items by key in parallel without atomics: an MSD counting sort whose buckets
// are reduced in cache. Shared by the topology measures (edges by their lower vertex,
// vertices by position; engine/topology.cpp).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg::detail {

// reduce_buckets sums per_bucket(items, count) over buckets [0, bucket_count), where
// emit_all(i, emit) calls emit(bucket, item) for each item that source i contributes.
// emit_all runs several times per source, in parallel. Items come in no particular order.
//
// Atomic per-bucket counters cost more than the whole sort (random cache misses, locked
// adds), so this is an MSD radix sort instead: items are spread over at most 256 coarse
// bucket ranges with per-chunk counts, then each range is sorted into its buckets and
// reduced locally, in cache. Ranges are done in a few rounds, each regenerating the
// items but keeping only its ranges': that is cheaper than first-touching hundreds of
// megabytes at once. The result does not depend on the thread count.
inline constexpr std::size_t kMaxRanges = 256;
inline constexpr std::uint64_t kMinRoundBytes = std::uint64_t{32} << 20;
inline constexpr std::uint64_t kMaxRounds = 4;

template <class Result, class Item, class EmitAll, class PerBucket>
Result reduce_buckets(std::size_t bucket_count, std::size_t source_count, const EmitAll& emit_all,
                      const PerBucket& per_bucket) {
  if (bucket_count == 0 || source_count == 0) return Result{};
  int shift = 0;
  while (((bucket_count - 1) >> shift) >= kMaxRanges) ++shift;
  const std::size_t ranges = ((bucket_count - 1) >> shift) + 1;
  constexpr std::size_t kChunk = std::size_t{1} << 16;
  const std::size_t chunks = (source_count + kChunk - 1) / kChunk;
  auto for_chunks = [&](auto&& body) {
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      const std::size_t end = std::min(source_count, (c + 1) * kChunk);
      for (std::size_t i = c * kChunk; i < end; ++i)
        emit_all(i, [&](std::size_t b, Item item) { body(c, b >> shift, b, item); });
    });
  };

  // cursor[c * ranges + r] counts chunk c's items in range r, then becomes where chunk c
  // puts its next one (a round's ranges are contiguous, chunks in order within a range).
  std::vector<std::uint64_t> cursor(chunks * ranges, 0);
  for_chunks([&](std::size_t c, std::size_t r, std::size_t, Item) { ++cursor[c * ranges + r]; });
  std::vector<std::uint64_t> range_size(ranges, 0);
  for (std::size_t c = 0; c < chunks; ++c)
    for (std::size_t r = 0; r < ranges; ++r) range_size[r] += cursor[c * ranges + r];

  struct Entry {
    std::uint32_t bucket;
    Item item;
  };
  std::uint64_t all = 0;
  for (std::uint64_t size : range_size) all += size;
  const std::uint64_t round_bytes = std::max<std::uint64_t>(kMinRoundBytes, all * sizeof(Entry) / kMaxRounds + 1);
  Buffer<Entry> entries;  // reused by every round
  std::vector<std::uint64_t> range_start(ranges + 1);
  struct Scratch {
    std::vector<std::size_t> start, fill;
    std::vector<Item> items;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  Result result{};
  for (std::size_t r0 = 0, r1 = 0; r0 < ranges; r0 = r1) {
    std::uint64_t total = 0;
    for (; r1 < ranges && (r1 == r0 || (total + range_size[r1]) * sizeof(Entry) <= round_bytes); ++r1) {
      range_start[r1] = total;
      for (std::size_t c = 0; c < chunks; ++c) total += std::exchange(cursor[c * ranges + r1], total);
    }
    range_start[r1] = total;
    entries.clear();  // growing then copies nothing
    entries.resize(total);
    for_chunks([&](std::size_t c, std::size_t r, std::size_t b, Item item) {
      if (r >= r0 && r < r1) entries[cursor[c * ranges + r]++] = {static_cast<std::uint32_t>(b), item};
    });
    // Per range, a counting sort by bucket in per-thread scratch memory.
    result += tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(r0, r1, 1), Result{},
        [&](const tbb::blocked_range<std::size_t>& rr, Result acc) {
          Scratch& s = scratch.local();
          for (std::size_t r = rr.begin(); r != rr.end(); ++r) {
            const std::size_t first = r << shift, count = std::min(bucket_count, (r + 1) << shift) - first;
            const Entry* e = entries.data() + range_start[r];
            const std::size_t n = static_cast<std::size_t>(range_start[r + 1] - range_start[r]);
            s.start.assign(count + 1, 0);
            for (std::size_t i = 0; i < n; ++i) ++s.start[e[i].bucket - first + 1];
            for (std::size_t k = 0; k < count; ++k) s.start[k + 1] += s.start[k];
            s.fill.assign(s.start.begin(), s.start.end() - 1);
            s.items.resize(n);
            for (std::size_t i = 0; i < n; ++i) s.items[s.fill[e[i].bucket - first]++] = e[i].item;
            for (std::size_t k = 0; k < count; ++k)
              acc += per_bucket(s.items.data() + s.start[k], s.start[k + 1] - s.start[k]);
          }
          return acc;
        },
        [](Result a, const Result& b) { return a += b; });
  }
  return result;
}

}  // namespace eg::detail
