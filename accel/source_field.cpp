#include "accel/source_field.h"

#include <mutex>
#include <unordered_map>
#include <vector>

#include "engine/voxel_dispatch.h"

namespace eg {
namespace {

class SourceField final : public SampleField {
 public:
  explicit SourceField(const VolumeSource& source) : source_(source), info_(source.info()) {
    for (int a = 0; a < 3; ++a) tiles_[a] = (info_.dims[a] + kTile - 1) / kTile;
  }

  double value(std::int64_t x, std::int64_t y, std::int64_t z) const override {
    const std::int64_t t[3] = {x / kTile, y / kTile, z / kTile};
    const Tile& tile = fetch(t[0] + tiles_[0] * (t[1] + tiles_[1] * t[2]), t);
    return tile.values[std::size_t((x - tile.lo[0]) + tile.n[0] * ((y - tile.lo[1]) + tile.n[1] * (z - tile.lo[2])))];
  }
  Dims dims() const override { return info_.dims; }
  Vec3 spacing() const override { return info_.spacing; }
  Vec3 origin() const override { return info_.origin; }
  VoxelType type() const override { return info_.type; }

 private:
  static constexpr std::int64_t kTile = 32;
  struct Tile {
    Dims lo{}, n{};
    std::vector<double> values;
  };

  const Tile& fetch(std::int64_t index, const std::int64_t t[3]) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = cache_.find(index);
    if (it != cache_.end()) return *it->second;
    auto tile = std::make_unique<Tile>();
    Dims hi;
    for (int a = 0; a < 3; ++a) {
      tile->lo[a] = t[a] * kTile;
      hi[a] = std::min(info_.dims[a], tile->lo[a] + kTile) - 1;
      tile->n[a] = hi[a] - tile->lo[a] + 1;
    }
    Buffer<unsigned char> bytes;
    source_.read_box(tile->lo, hi, bytes);
    tile->values.resize(std::size_t(tile->n[0] * tile->n[1] * tile->n[2]));
    with_voxel_type(info_.type, [&](auto tag) {
      using T = voxel_of<decltype(tag)>;
      const T* v = reinterpret_cast<const T*>(bytes.data());
      for (std::size_t i = 0; i < tile->values.size(); ++i) tile->values[i] = double(v[i]);
    });
    return *cache_.emplace(index, std::move(tile)).first->second;
  }

  const VolumeSource& source_;
  const VolumeInfo info_;
  std::int64_t tiles_[3];
  mutable std::mutex mutex_;
  mutable std::unordered_map<std::int64_t, std::unique_ptr<Tile>> cache_;
};

}  // namespace

std::unique_ptr<SampleField> source_sample_field(const VolumeSource& source) {
  return std::make_unique<SourceField>(source);
}

}  // namespace eg
