#include "accel/values_sink.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/isovalue_error.h"
#include "engine/vertex_values.h"

namespace eg {
namespace {

std::string dims_text(const Dims& d) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

class ValuesSink final : public MeshSink {
 public:
  ValuesSink(MeshSink& inner, const VolumeSource& values, const VolumeInfo& info, const BrickGrid& grid)
      : inner_(inner), values_(&values), info_(info), grid_(grid) {
    if (values.info().dims != info.dims)
      throw Error(ErrorCode::InvalidArgument, "the values volume has " + dims_text(values.info().dims) +
                                                  " samples, the volume " + dims_text(info.dims));
  }

  void append(const MeshPiece& piece) override {
    sample(piece.positions, piece.vertex_count);
    MeshPiece with = piece;
    with.values = values_out_.data();
    inner_.append(with);
  }
  void finish() override { inner_.finish(); }

 private:
  // values_out_ = the values at `count` positions, brick by brick.
  void sample(const float* positions, std::size_t count) {
    values_out_.resize(count);
    by_brick_.clear();
    for (std::size_t v = 0; v < count; ++v) by_brick_.emplace_back(brick_of(positions + 3 * v), std::uint32_t(v));
    std::sort(by_brick_.begin(), by_brick_.end());
    for (std::size_t begin = 0; begin < by_brick_.size();) {
      std::size_t end = begin;
      while (end < by_brick_.size() && by_brick_[end].first == by_brick_[begin].first) ++end;
      // The brick's cells and their corners, one sample more for positions rounded past a face.
      const BrickBox box = grid_.with_halo(grid_.box(by_brick_[begin].first), 1);
      values_->read_box(box.lo, box.hi, samples_);
      const VolumeView view{samples_.data(),
                            {box.hi[0] - box.lo[0] + 1, box.hi[1] - box.lo[1] + 1, box.hi[2] - box.lo[2] + 1},
                            values_->info().type, info_.spacing, info_.origin};
      points_.clear();
      for (std::size_t i = begin; i < end; ++i) {
        const float* p = positions + 3 * std::size_t(by_brick_[i].second);
        points_.insert(points_.end(), p, p + 3);
      }
      results_.resize(end - begin);
      vertex_values(points_.data(), end - begin, SampleBox{view, box.lo, info_.dims}, results_.data());
      for (std::size_t i = begin; i < end; ++i) values_out_[by_brick_[i].second] = results_[i - begin];
      begin = end;
    }
  }

  // The brick holding the cell of position p (clamped to the grid).
  std::int64_t brick_of(const float* p) const {
    Dims c;
    for (int a = 0; a < 3; ++a) {
      const double u = (double(p[a]) - info_.origin[a]) / info_.spacing[a];
      const std::int64_t cell = u > 0 ? std::int64_t(std::floor(u)) : 0;  // NaN -> 0
      c[a] = std::clamp<std::int64_t>(cell / grid_.brick(), 0, grid_.counts()[a] - 1);
    }
    return grid_.index(c);
  }

  MeshSink& inner_;
  const VolumeSource* values_ = nullptr;
  const VolumeInfo info_;
  const BrickGrid grid_;
  Buffer<float> values_out_, points_, results_;
  Buffer<unsigned char> samples_;
  std::vector<std::pair<std::int64_t, std::uint32_t>> by_brick_;
};

}  // namespace

std::unique_ptr<MeshSink> values_sink(MeshSink& inner, const VolumeSource& values, const VolumeInfo& info,
                                      const BrickGrid& grid) {
  return std::make_unique<ValuesSink>(inner, values, info, grid);
}

}  // namespace eg
