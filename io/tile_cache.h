// A least-recently-used cache of decoded tiles, bounded by bytes: a tile is loaded once
// however many threads ask for it at the same time, and the tiles used longest ago are
// dropped while the total is over the capacity (a tile still held by a reader stays
// alive until that reader lets go of it). Used by the .vdb source for its tile grids.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>

namespace eg::io {

template <class Tile>
class TileCache {
 public:
  explicit TileCache(std::size_t capacity_bytes) : capacity_(capacity_bytes) {}

  // The tile `key`, from the cache or from load(), which returns
  // std::pair<std::shared_ptr<const Tile>, std::size_t bytes>. An exception from load()
  // reaches the caller and caches nothing.
  template <class Load>
  std::shared_ptr<const Tile> get(std::uint64_t key, Load&& load) {
    std::shared_ptr<Slot> slot;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = slots_.find(key);
      if (it == slots_.end()) {
        lru_.push_front(key);
        it = slots_.emplace(key, Entry{std::make_shared<Slot>(), lru_.begin()}).first;
      } else {
        lru_.splice(lru_.begin(), lru_, it->second.at);
      }
      slot = it->second.slot;
    }
    std::lock_guard<std::mutex> loading(slot->mutex);  // one load per tile; others wait
    if (slot->tile) return slot->tile;
    auto [tile, bytes] = load();
    slot->tile = tile;
    std::lock_guard<std::mutex> lock(mutex_);
    ++loads_;
    auto it = slots_.find(key);
    if (it != slots_.end() && it->second.slot == slot) {  // not evicted while loading
      slot->bytes = bytes;
      total_ += bytes;
      evict_beyond_capacity(key);
    }
    return tile;
  }

  std::size_t loads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return loads_;
  }
  std::size_t bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return total_;
  }

 private:
  struct Slot {
    std::mutex mutex;
    std::shared_ptr<const Tile> tile;
    std::size_t bytes = 0;  // counted in total_ while cached
  };
  struct Entry {
    std::shared_ptr<Slot> slot;
    std::list<std::uint64_t>::iterator at;  // in lru_
  };

  // Under mutex_, from the least recently used. Keeps `keep` (the tile just loaded,
  // even when it alone is over the capacity) and tiles still loading (not counted yet).
  void evict_beyond_capacity(std::uint64_t keep) {
    auto it = lru_.end();
    while (total_ > capacity_ && it != lru_.begin()) {
      --it;
      const auto s = slots_.find(*it);
      if (*it == keep || s->second.slot->bytes == 0) continue;
      total_ -= s->second.slot->bytes;
      s->second.slot->bytes = 0;
      slots_.erase(s);
      it = lru_.erase(it);
    }
  }

  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::unordered_map<std::uint64_t, Entry> slots_;
  std::list<std::uint64_t> lru_;  // most recently used first
  std::size_t total_ = 0;
  std::size_t loads_ = 0;
};

}  // namespace eg::io
