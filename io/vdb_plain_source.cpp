// The source over a plain .vdb from another tool: one scalar grid (the only one, or the
// one ReadOptions::grid names), read with OpenVDB's delayed loading (a single grid may
// be as large as the volume, so only the leaves a box touches are loaded) after
// vdb::check_grid_for_delayed_loading has walked its bytes.
#include <openvdb/io/File.h>

#include <cmath>
#include <limits>
#include <optional>

#include "engine/voxel_dispatch.h"
#include "io/vdb_box_copy.h"
#include "io/text_excerpt.h"
#include "io/vdb_sources.h"
#include "io/volume_payload.h"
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

std::string grid_list(const std::vector<GridEntry>& grids) {
  std::string s;
  for (const GridEntry& e : grids) {
    if (!s.empty()) s += ", ";
    s += "'" + excerpt(grid_name(e)) + "' (" + excerpt(e.type) + ")";
    if (s.size() > 300) return s + ", ...";
  }
  return s;
}

// The grid to read: ReadOptions::grid by name, else the only scalar grid.
std::size_t choose_grid(const std::string& path, const std::vector<GridEntry>& grids, const std::string& wanted) {
  if (!wanted.empty()) {
    for (std::size_t i = 0; i < grids.size(); ++i)
      if (grid_name(grids[i]) == wanted || grids[i].unique_name == wanted) {
        if (!is_scalar_grid_type(grids[i].type))
          fail(ErrorCode::Unsupported, path,
               "grid '" + excerpt(wanted) + "' is not a scalar grid (" + excerpt(grids[i].type) +
                   "; supported: float, double, int32, int64)");
        return i;
      }
    fail(ErrorCode::InvalidInput, path, "no grid named '" + excerpt(wanted) + "' (grids: " + grid_list(grids) + ")");
  }
  std::vector<std::size_t> scalar;
  for (std::size_t i = 0; i < grids.size(); ++i)
    if (is_scalar_grid_type(grids[i].type)) scalar.push_back(i);
  if (scalar.empty())
    fail(ErrorCode::Unsupported, path,
         "no scalar grid (grids: " + grid_list(grids) + "; supported: float, double, int32, int64)");
  if (scalar.size() > 1) {
    std::vector<GridEntry> listed;
    for (std::size_t i : scalar) listed.push_back(grids[i]);
    fail(ErrorCode::InvalidInput, path,
         std::to_string(scalar.size()) + " scalar grids (" + grid_list(listed) + "): choose one with --grid NAME");
  }
  return scalar[0];
}

// The name io::File::readGrid finds exactly grid i by: "name[N]" for OpenVDB's unique
// names, the plain name when it is the first grid of that name.
std::string file_lookup_name(const std::string& path, const std::vector<GridEntry>& grids, std::size_t i) {
  const std::string& unique = grids[i].unique_name;
  const std::size_t mark = unique.find('\x1e');
  if (mark != std::string::npos) {
    const std::string suffix = unique.substr(mark + 1);
    if (suffix.empty() || suffix.find_first_not_of("0123456789") != std::string::npos)
      fail(ErrorCode::InvalidInput, path, "corrupt OpenVDB file: grid name '" + excerpt(unique) + "'");
    return unique.substr(0, mark) + "[" + suffix + "]";
  }
  for (std::size_t j = 0; j < i; ++j)
    if (grid_name(grids[j]) == unique)
      fail(ErrorCode::Unsupported, path, "two grids named '" + excerpt(unique) + "' in an order OpenVDB cannot tell apart");
  return unique;
}

class PlainSource final : public VolumeSource {
 public:
  PlainSource(const std::string& path, const ReadOptions& options, const ArchiveReader& reader) : path_(path) {
    const std::vector<GridEntry>& grids = reader.entries();
    const std::size_t index = choose_grid(path, grids, options.grid);
    const std::string name = grid_name(grids[index]);
    const openvdb::GridBase::Ptr meta = reader.read_metadata(index);
    const auto kind = kind_of(*meta);
    if (!kind) fail(ErrorCode::Unsupported, path_, "grid '" + excerpt(name) + "' is not a scalar grid");
    kind_ = *kind;
    info_.type = kind_ == GridKind::Float   ? VoxelType::Float32
                 : kind_ == GridKind::Int32 ? VoxelType::Int32
                                            : VoxelType::Float64;
    info_.level_set = meta->getGridClass() == openvdb::GRID_LEVEL_SET;
    reader.check_for_delayed_loading(index);  // OpenVDB trusts every size in the tree: checked first
    openvdb::io::File file(path_);
    file.setCopyMaxBytes(0);  // read the file in place, no private copy in /tmp
    file.open(/*delayLoad=*/true);
    grid_ = file.readGrid(file_lookup_name(path, grids, index));
    // Inactive voxels read as the background (or their tile's value): a fog volume or a
    // level set closes one voxel outside its active box, so the box is padded by one.
    const openvdb::CoordBBox box = grid_->evalActiveVoxelBoundingBox();
    if (box.empty()) fail(ErrorCode::InvalidInput, path_, "grid '" + excerpt(name) + "' has no active voxels");
    for (int a = 0; a < 3; ++a)
      if (box.min()[a] == std::numeric_limits<std::int32_t>::min() || box.max()[a] == std::numeric_limits<std::int32_t>::max())
        fail(ErrorCode::Unsupported, path_, "grid '" + excerpt(name) + "' reaches the end of OpenVDB's coordinates");
    offset_ = box.min() - Coord(1, 1, 1);
    for (int a = 0; a < 3; ++a) info_.dims[a] = std::int64_t(box.max()[a]) - box.min()[a] + 3;
    volume_bytes(path_, info_.dims, info_.type);  // the box's byte count must not overflow
    read_placement(name);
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
  // Spacing, direction and origin from the transform, which must be linear (any affine
  // map: scaled, rotated, flipped). Index axis a moves by row a of its matrix (OpenVDB
  // multiplies row vectors): its length is the spacing, its unit vector the direction.
  void read_placement(const std::string& name) {
    const openvdb::math::Transform& xf = grid_->constTransform();
    if (!xf.isLinear())
      fail(ErrorCode::Unsupported, path_, "grid '" + excerpt(name) + "' has a non-linear (frustum) transform");
    const openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    for (int a = 0; a < 3; ++a) {
      const double length = std::sqrt(m(a, 0) * m(a, 0) + m(a, 1) * m(a, 1) + m(a, 2) * m(a, 2));
      if (!(length > 0) || !std::isfinite(length))
        fail(ErrorCode::InvalidInput, path_, "grid '" + excerpt(name) + "' has a degenerate transform");
      info_.spacing[a] = length;
      for (int r = 0; r < 3; ++r) info_.direction[3 * r + a] = m(a, r) / length;
    }
    const openvdb::Vec3d o = xf.indexToWorld(offset_);
    for (int a = 0; a < 3; ++a) info_.origin[a] = o[a];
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
