// The source over a plain .vdb from another tool: its first scalar grid, read with
// OpenVDB's delayed loading (a single grid may be as large as the volume, so only the
// leaves a box touches are loaded).
#include <openvdb/io/File.h>

#include <cmath>
#include <optional>

#include "engine/voxel_dispatch.h"
#include "io/vdb_box_copy.h"
#include "io/vdb_sources.h"
#include "io/volume_sources.h"

namespace eg::io::vdb {

namespace {

// The scalar grid types read from other tools' files.
enum class GridKind { Float, Double, Int32, Int64 };

std::optional<GridKind> kind_of(const openvdb::GridBase& g) {
  if (g.isType<openvdb::FloatGrid>()) return GridKind::Float;
  if (g.isType<openvdb::DoubleGrid>()) return GridKind::Double;
  if (g.isType<openvdb::Int32Grid>()) return GridKind::Int32;
  if (g.isType<openvdb::Int64Grid>()) return GridKind::Int64;
  return std::nullopt;
}

template <class F>
decltype(auto) with_grid_kind(GridKind kind, F&& f) {
  switch (kind) {
    case GridKind::Float: return f(static_cast<const openvdb::FloatGrid*>(nullptr));
    case GridKind::Double: return f(static_cast<const openvdb::DoubleGrid*>(nullptr));
    case GridKind::Int32: return f(static_cast<const openvdb::Int32Grid*>(nullptr));
    case GridKind::Int64: return f(static_cast<const openvdb::Int64Grid*>(nullptr));
  }
  throw Error(ErrorCode::Internal, "unknown grid kind");
}

class PlainSource final : public VolumeSource {
 public:
  PlainSource(const std::string& path, const ReadOptions& options, const ArchiveReader& reader) : path_(path) {
    const openvdb::GridBase* chosen = nullptr;
    openvdb::GridBase::Ptr meta;
    for (std::size_t i = 0; i < reader.grids().size() && !chosen; ++i) {
      meta = reader.read_metadata(i);
      if (kind_of(*meta)) chosen = meta.get();
    }
    if (!chosen) {
      const openvdb::GridBase::Ptr g = reader.read_metadata(0);
      fail(ErrorCode::Unsupported, path_,
           "grid '" + g->getName() + "' is not a scalar grid (" + g->valueType() +
               "; supported: float, double, int32, int64)");
    }
    kind_ = *kind_of(*chosen);
    info_.type = kind_ == GridKind::Float   ? VoxelType::Float32
                 : kind_ == GridKind::Int32 ? VoxelType::Int32
                                            : VoxelType::Float64;
    openvdb::io::File file(path_);
    file.setCopyMaxBytes(0);  // read the file in place, no private copy in /tmp
    file.open(/*delayLoad=*/true);
    grid_ = file.readGrid(chosen->getName());
    const openvdb::CoordBBox box = grid_->evalActiveVoxelBoundingBox();
    if (box.empty()) fail(ErrorCode::InvalidInput, path_, "grid '" + chosen->getName() + "' has no active voxels");
    offset_ = box.min();
    for (int a = 0; a < 3; ++a) info_.dims[a] = std::int64_t(box.max()[a]) - box.min()[a] + 1;
    read_placement(chosen->getName());
    if (options.spacing) info_.spacing = *options.spacing;
    if (options.origin) info_.origin = *options.origin;
  }

  const VolumeInfo& info() const override { return info_; }

  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    const Dims n = checked_box(info_, lo, hi);
    out.resize(std::size_t(n[0] * n[1] * n[2]) * voxel_size(info_.type));
    const Coord at(int(lo[0] + offset_.x()), int(lo[1] + offset_.y()), int(lo[2] + offset_.z()));
    reading(path_, [&] {
      with_grid_kind(kind_, [&](auto grid_tag) {
        using GridT = std::remove_const_t<std::remove_pointer_t<decltype(grid_tag)>>;
        with_voxel_type(info_.type, [&](auto tag) {
          using T = voxel_of<decltype(tag)>;
          copy_box(static_cast<const GridT&>(*grid_), at, n, reinterpret_cast<T*>(out.data()), n[0], n[0] * n[1]);
        });
      });
    });
  }

 private:
  // Spacing and origin from the transform, which must be a scale and a translation.
  void read_placement(const std::string& name) {
    const openvdb::math::Transform& xf = grid_->constTransform();
    const openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    bool scale_translate = xf.isLinear();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (r != c && m(r, c) != 0.0) scale_translate = false;
    for (int a = 0; a < 3; ++a)
      if (!(m(a, a) > 0.0) || !std::isfinite(m(a, a))) scale_translate = false;
    if (!scale_translate)
      fail(ErrorCode::Unsupported, path_,
           "grid '" + name + "' has a rotated, flipped or non-linear transform (only scale and translation)");
    const openvdb::Vec3d o = xf.indexToWorld(offset_);
    for (int a = 0; a < 3; ++a) {
      info_.spacing[a] = m(a, a);
      info_.origin[a] = o[a];
    }
  }

  std::string path_;
  VolumeInfo info_;
  GridKind kind_ = GridKind::Float;
  Coord offset_{0, 0, 0};  // index of sample (0, 0, 0)
  openvdb::GridBase::ConstPtr grid_;  // delayed loading: leaves load on first touch
};

}  // namespace

std::unique_ptr<VolumeSource> open_plain_source(const std::string& path, const ReadOptions& options,
                                                const ArchiveReader& reader) {
  return std::make_unique<PlainSource>(path, options, reader);
}

}  // namespace eg::io::vdb
