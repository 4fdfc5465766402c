// eg::open_volume_source (by extension: .vdb, else the volume formats read in place) and
// eg::view_source (caller memory).
#include <cstring>

#include "io/vdb_volume.h"
#include "io/volume_error.h"
#include "io/volume_header.h"
#include "io/volume_sources.h"

namespace eg {

namespace io {

Dims checked_box(const VolumeInfo& info, const Dims& lo, const Dims& hi) {
  Dims n{};
  for (int a = 0; a < 3; ++a) {
    if (lo[a] < 0 || hi[a] < lo[a] || hi[a] >= info.dims[a])
      throw Error(ErrorCode::InvalidArgument,
                  "box [" + std::to_string(lo[0]) + " " + std::to_string(lo[1]) + " " + std::to_string(lo[2]) + "] - [" +
                      std::to_string(hi[0]) + " " + std::to_string(hi[1]) + " " + std::to_string(hi[2]) +
                      "] is not inside the volume " + layout_text(info.dims, info.type));
    n[a] = hi[a] - lo[a] + 1;
  }
  return n;
}

}  // namespace io

namespace {

class ViewSource final : public VolumeSource {
 public:
  explicit ViewSource(const VolumeView& view) : view_(view) {
    view.validate();
    info_ = {view.dims, view.type, view.spacing, view.origin, view.direction};
  }
  const VolumeInfo& info() const override { return info_; }

  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    const Dims n = io::checked_box(info_, lo, hi);
    const std::size_t vs = voxel_size(info_.type);
    const Dims& d = info_.dims;
    out.resize(std::size_t(n[0] * n[1] * n[2]) * vs);
    const auto* src = static_cast<const unsigned char*>(view_.data);
    unsigned char* dst = out.data();
    const std::size_t row = std::size_t(n[0]) * vs;
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y, dst += row)
        std::memcpy(dst, src + std::size_t((z * d[1] + y) * d[0] + lo[0]) * vs, row);
  }

 private:
  VolumeView view_;
  VolumeInfo info_;
};

}  // namespace

std::unique_ptr<VolumeSource> open_volume_source(const std::string& path, const ReadOptions& options) {
  return io::out_of_memory_is_input(path, [&] {
    if (io::ends_with_nocase(path, ".vdb")) return io::open_vdb_source(path, options);
    return io::open_raw_source(path, io::describe_volume(path, options));
  });
}

std::unique_ptr<VolumeSource> view_source(const VolumeView& view) { return std::make_unique<ViewSource>(view); }

}  // namespace eg
