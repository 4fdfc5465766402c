#include "engine/sample_field.h"

#include "engine/voxel_dispatch.h"

namespace eg {
namespace {

template <class T>
class ViewSampleField final : public SampleField {
 public:
  explicit ViewSampleField(const VolumeView& v) : data_(static_cast<const T*>(v.data)), view_(v) {}
  double value(std::int64_t x, std::int64_t y, std::int64_t z) const override {
    return double(data_[x + view_.dims[0] * (y + view_.dims[1] * z)]);
  }
  Dims dims() const override { return view_.dims; }
  Vec3 spacing() const override { return view_.spacing; }
  Vec3 origin() const override { return view_.origin; }
  VoxelType type() const override { return view_.type; }

 private:
  const T* data_;
  VolumeView view_;
};

}  // namespace

std::unique_ptr<SampleField> view_sample_field(const VolumeView& view) {
  view.validate();
  return with_voxel_type(view.type, [&](auto tag) -> std::unique_ptr<SampleField> {
    return std::make_unique<ViewSampleField<voxel_of<decltype(tag)>>>(view);
  });
}

}  // namespace eg
