// VdbSource: boxes of samples from a .vdb, converted by `edgegroups brick` (one or more
// slab grids with edgegroups metadata) or plain (one scalar grid from any tool).
#include <openvdb/io/File.h>

#include <algorithm>
#include <cerrno>
#include <sys/stat.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <list>
#include <mutex>

#include "accel/brick_grid.h"
#include "engine/voxel_dispatch.h"
#include "io/vdb_grid.h"
#include "io/vdb_volume.h"
#include "io/volume_error.h"
#include "io/volume_sources.h"

namespace eg::io {

namespace {

using openvdb::Coord;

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

// Copies the index box [lo, lo + n) of `grid` into out (x fastest, rows of `row`
// samples, slices of `slice` samples): leaf buffers where there are leaves (VDB leaves
// are z fastest: a transpose), the tile or background value elsewhere.
template <class GridT, class T>
void copy_box(const GridT& grid, const Coord& lo, const Dims& n, T* out, std::int64_t row, std::int64_t slice) {
  auto acc = grid.getConstAccessor();
  const Coord hi(lo.x() + int(n[0]) - 1, lo.y() + int(n[1]) - 1, lo.z() + int(n[2]) - 1);
  for (int bz = lo.z() & ~7; bz <= hi.z(); bz += 8)
    for (int by = lo.y() & ~7; by <= hi.y(); by += 8)
      for (int bx = lo.x() & ~7; bx <= hi.x(); bx += 8) {
        const int x0 = std::max(bx, lo.x()), x1 = std::min(bx + 7, hi.x());
        const int y0 = std::max(by, lo.y()), y1 = std::min(by + 7, hi.y());
        const int z0 = std::max(bz, lo.z()), z1 = std::min(bz + 7, hi.z());
        const Coord block(bx, by, bz);
        if (const auto* leaf = acc.probeConstLeaf(block)) {
          const auto* d = leaf->buffer().data();
          for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y) {
              T* o = out + (z - lo.z()) * slice + (y - lo.y()) * row - lo.x();
              for (int x = x0; x <= x1; ++x) o[x] = static_cast<T>(d[((x & 7) << 6) | ((y & 7) << 3) | (z & 7)]);
            }
        } else {
          const T v = static_cast<T>(acc.getValue(block));
          for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y) {
              T* o = out + (z - lo.z()) * slice + (y - lo.y()) * row - lo.x();
              std::fill(o + x0, o + x1 + 1, v);
            }
        }
      }
}

// OpenVDB trusts the offsets and string lengths in a file: a truncated file can make it
// allocate and copy gigabytes or read past the end. So the file's layout (header,
// file metadata, grid descriptors and their byte ranges) is checked against its size
// first; this walks the same fields io::File::open reads (Archive::readHeader,
// MetaMap::readMeta, GridDescriptor::read).
class LayoutCheck {
 public:
  explicit LayoutCheck(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
    in_.seekg(0, std::ios::end);
    size_ = std::int64_t(in_.tellg());
    in_.seekg(0);
  }

  void run() {
    if (size_ < 8 || number<std::int64_t>() != openvdb::OPENVDB_MAGIC)
      fail(ErrorCode::InvalidInput, path_, "not an OpenVDB file (bad magic number)");
    const auto version = number<std::uint32_t>();
    if (version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) return;  // old layouts: OpenVDB's checks only
    skip(8);                                     // library version
    const bool has_offsets = number<char>() != 0;
    skip(36);                                    // UUID as text
    for (auto n = number<std::uint32_t>(); n > 0; --n) {  // file metadata: name, type, value
      skip_string();
      skip_string();
      skip_string();
    }
    if (!has_offsets) return;  // written as a stream: nothing to check against
    const auto grids = number<std::int32_t>();
    if (grids < 0) corrupt();
    for (std::int32_t g = 0; g < grids; ++g) {
      skip_string();  // unique name
      skip_string();  // grid type
      skip_string();  // instance parent
      const auto grid_pos = number<std::int64_t>(), block_pos = number<std::int64_t>(), end_pos = number<std::int64_t>();
      if (grid_pos != pos() || block_pos < grid_pos || end_pos < block_pos) corrupt();
      if (end_pos > size_) fail(ErrorCode::InvalidInput, path_, "truncated OpenVDB file: a grid ends past the end of the file");
      in_.seekg(end_pos);
    }
  }

 private:
  template <class N>
  N number() {
    N n{};
    if (pos() + std::int64_t(sizeof n) > size_) truncated();
    in_.read(reinterpret_cast<char*>(&n), sizeof n);
    return n;
  }
  void skip(std::int64_t n) {
    if (n < 0 || pos() + n > size_) truncated();
    in_.seekg(pos() + n);
  }
  void skip_string() { skip(std::int64_t(number<std::uint32_t>())); }
  std::int64_t pos() { return std::int64_t(in_.tellg()); }
  [[noreturn]] void truncated() const { fail(ErrorCode::InvalidInput, path_, "truncated OpenVDB file: its header ends early"); }
  [[noreturn]] void corrupt() const { fail(ErrorCode::InvalidInput, path_, "corrupt OpenVDB file: bad grid offsets"); }

  std::string path_;
  std::ifstream in_;
  std::int64_t size_ = 0;
};

struct Slab {
  std::string grid;        // name in the file
  std::int64_t z0 = 0, z1 = 0;  // samples z in [z0, z1)
};

template <class M>
const M* meta(const openvdb::MetaMap& m, const char* key) {
  const auto p = m.getMetadata<M>(key);
  return p.get();
}

class VdbSource final : public VolumeSource {
 public:
  VdbSource(const std::string& path, const ReadOptions& options) : path_(path), file_(path) {
    file_.setCopyMaxBytes(0);  // read the file in place, no private copy in /tmp
    file_.open(/*delayLoad=*/true);
    const openvdb::GridPtrVecPtr grids = file_.readAllGridMetadata();
    if (!grids || grids->empty()) fail(ErrorCode::InvalidInput, path, "the OpenVDB file holds no grid");
    if ((*grids)[0]->getMetadata<openvdb::Int32Metadata>(vdb::kFormatKey))
      open_converted(*grids);
    else
      open_plain(*grids);
    if (options.spacing) info_.spacing = *options.spacing;
    if (options.origin) info_.origin = *options.origin;
  }

  const VolumeInfo& info() const override { return info_; }

  std::optional<BrickRanges> stored_ranges(std::int64_t brick) const override {
    if (!ranges_ || ranges_->brick != brick) return std::nullopt;
    return ranges_;
  }

  void read_box(const Dims& lo, const Dims& hi, Buffer<unsigned char>& out) const override {
    const Dims n = checked_box(info_, lo, hi);
    out.resize(std::size_t(n[0] * n[1] * n[2]) * voxel_size(info_.type));
    try {
      for (std::size_t s = 0; s < slabs_.size(); ++s) {
        const std::int64_t z0 = std::max(lo[2], slabs_[s].z0), z1 = std::min(hi[2] + 1, slabs_[s].z1);
        if (z0 >= z1) continue;
        const openvdb::GridBase::ConstPtr grid = slab_grid(s);
        const Coord at(int(lo[0] + offset_.x()), int(lo[1] + offset_.y()), int(z0 + offset_.z()));
        with_grid_kind(kind_, [&](auto grid_tag) {
          using GridT = std::remove_const_t<std::remove_pointer_t<decltype(grid_tag)>>;
          const auto& typed = static_cast<const GridT&>(*grid);
          with_voxel_type(info_.type, [&](auto tag) {
            using T = voxel_of<decltype(tag)>;
            T* dst = reinterpret_cast<T*>(out.data()) + (z0 - lo[2]) * n[0] * n[1];
            copy_box(typed, at, {n[0], n[1], z1 - z0}, dst, n[0], n[0] * n[1]);
          });
        });
      }
    } catch (const openvdb::Exception& e) {
      fail(ErrorCode::InvalidInput, path_, "corrupt OpenVDB data: " + vdb::one_line(e.what()));
    } catch (const Error&) {
      throw;
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      fail(ErrorCode::InvalidInput, path_, "corrupt OpenVDB data: " + vdb::one_line(e.what()));
    }
  }

 private:
  // Files from convert_to_vdb: every grid a slab, geometry and ranges from the metadata.
  void open_converted(const openvdb::GridPtrVec& grids) {
    const openvdb::GridBase& first = *grids[0];
    const auto* dims = meta<openvdb::Vec3IMetadata>(first, vdb::kDimsKey);
    const auto* type = meta<openvdb::StringMetadata>(first, vdb::kTypeKey);
    const auto* spacing = meta<openvdb::Vec3DMetadata>(first, vdb::kSpacingKey);
    const auto* origin = meta<openvdb::Vec3DMetadata>(first, vdb::kOriginKey);
    const auto* brick = meta<openvdb::Int32Metadata>(first, vdb::kBrickKey);
    const auto* count = meta<openvdb::Int32Metadata>(first, vdb::kSlabsKey);
    const auto* version = meta<openvdb::Int32Metadata>(first, vdb::kFormatKey);
    if (version->value() > vdb::kFormatVersion)
      fail(ErrorCode::Unsupported, path_,
           "written by a newer edgegroups (format " + std::to_string(version->value()) + ")");
    const auto voxel_type = type ? parse_voxel_type(type->value()) : std::nullopt;
    if (!dims || !voxel_type || !spacing || !origin || !brick || !count || count->value() < 1 ||
        count->value() != int(grids.size()))
      bad_metadata("missing or inconsistent edgegroups metadata");
    for (int a = 0; a < 3; ++a) {
      info_.dims[a] = dims->value()[a];
      info_.spacing[a] = spacing->value()[a];
      info_.origin[a] = origin->value()[a];
      if (info_.dims[a] < 1) bad_metadata("bad edgegroups_dims");
    }
    info_.type = *voxel_type;
    slabs_.resize(std::size_t(count->value()));
    std::vector<bool> seen(slabs_.size(), false);
    const openvdb::GridBase* last = nullptr;
    for (const auto& g : grids) {
      const auto* index = meta<openvdb::Int32Metadata>(*g, vdb::kSlabKey);
      const auto* z = meta<openvdb::Vec2IMetadata>(*g, vdb::kSlabZKey);
      if (!index || !z || index->value() < 0 || index->value() >= count->value() || seen[std::size_t(index->value())])
        bad_metadata("bad slab metadata on grid '" + g->getName() + "'");
      seen[std::size_t(index->value())] = true;
      slabs_[std::size_t(index->value())] = {g->getName(), z->value()[0], z->value()[1]};
      if (index->value() + 1 == count->value()) last = g.get();
      const bool right_grid = with_voxel_type(info_.type, [&](auto tag) {
        return g->isType<vdb::StorageGrid<voxel_of<decltype(tag)>>>();
      });
      if (!right_grid) bad_metadata("grid '" + g->getName() + "' is not the grid type of " + type->value() + " voxels");
    }
    for (std::size_t s = 0; s < slabs_.size(); ++s)
      if (slabs_[s].z0 != (s == 0 ? 0 : slabs_[s - 1].z1) || slabs_[s].z1 <= slabs_[s].z0)
        bad_metadata("the slab grids do not tile the volume in z");
    if (slabs_.back().z1 != info_.dims[2]) bad_metadata("the slab grids do not tile the volume in z");
    kind_ = *kind_of(*grids[0]);
    if (const auto* text = last ? meta<openvdb::StringMetadata>(*last, vdb::kRangesKey) : nullptr)
      ranges_ = parse_ranges(text->value(), brick->value());
    cache_.resize(slabs_.size());
  }

  // A plain grid: the first one of a scalar type we read.
  void open_plain(const openvdb::GridPtrVec& grids) {
    const openvdb::GridBase* chosen = nullptr;
    for (const auto& g : grids)
      if (kind_of(*g)) {
        chosen = g.get();
        break;
      }
    if (!chosen) {
      const openvdb::GridBase& g = *grids[0];
      fail(ErrorCode::Unsupported, path_,
           "grid '" + g.getName() + "' is not a scalar grid (" + g.valueType() +
               "; supported: float, double, int32, int64)");
    }
    kind_ = *kind_of(*chosen);
    info_.type = kind_ == GridKind::Float ? VoxelType::Float32 : kind_ == GridKind::Int32 ? VoxelType::Int32 : VoxelType::Float64;
    const openvdb::GridBase::Ptr grid = file_.readGrid(chosen->getName());
    const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    if (box.empty()) fail(ErrorCode::InvalidInput, path_, "grid '" + chosen->getName() + "' has no active voxels");
    offset_ = box.min();
    for (int a = 0; a < 3; ++a) info_.dims[a] = std::int64_t(box.max()[a]) - box.min()[a] + 1;
    const openvdb::math::Transform& xf = grid->constTransform();
    const openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    bool scale_translate = xf.isLinear();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (r != c && m(r, c) != 0.0) scale_translate = false;
    for (int a = 0; a < 3; ++a)
      if (!(m(a, a) > 0.0) || !std::isfinite(m(a, a))) scale_translate = false;
    if (!scale_translate)
      fail(ErrorCode::Unsupported, path_,
           "grid '" + chosen->getName() + "' has a rotated, flipped or non-linear transform (only scale and translation)");
    const openvdb::Vec3d o = xf.indexToWorld(box.min());
    for (int a = 0; a < 3; ++a) {
      info_.spacing[a] = m(a, a);
      info_.origin[a] = o[a];
    }
    slabs_.push_back({chosen->getName(), 0, info_.dims[2]});
    cache_.resize(1);
    cache_[0] = grid;
    lru_.push_front(0);
  }

  BrickRanges parse_ranges(const std::string& text, int brick) const {
    if (brick < 1) bad_metadata("bad edgegroups_brick " + std::to_string(brick));
    const BrickGrid grid(info_.dims, brick);
    BrickRanges r;
    r.brick = brick;
    r.counts = grid.counts();
    const std::size_t n = std::size_t(grid.size());
    r.min.resize(n);
    r.max.resize(n);
    const char* p = text.c_str();
    for (std::size_t i = 0; i < 2 * n; ++i) {
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p) bad_metadata("edgegroups_brick_ranges holds fewer than " + std::to_string(2 * n) + " numbers");
      (i % 2 ? r.max : r.min)[i / 2] = v;
      p = end;
    }
    while (*p == ' ') ++p;
    if (*p) bad_metadata("edgegroups_brick_ranges holds more than " + std::to_string(2 * n) + " numbers");
    return r;
  }

  [[noreturn]] void bad_metadata(const std::string& problem) const { fail(ErrorCode::InvalidInput, path_, problem); }

  // The grid of slab s, read (topology only: leaf data loads on first touch) if it is
  // not among the kCachedSlabs most recently used.
  openvdb::GridBase::ConstPtr slab_grid(std::size_t s) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!cache_[s]) {
      // A file object per slab: the slab's grid holds the only reference to that
      // object's memory map, so evicting the slab unmaps the pages it touched (they
      // count in the resident set otherwise, however many slabs came before).
      openvdb::io::File slab_file(path_);
      slab_file.setCopyMaxBytes(0);
      slab_file.open(/*delayLoad=*/true);
      cache_[s] = slab_file.readGrid(slabs_[s].grid);
      if (lru_.size() >= kCachedSlabs) {
        cache_[lru_.back()].reset();  // readers still holding it keep it alive
        lru_.pop_back();
      }
    } else {
      lru_.remove(s);
    }
    lru_.push_front(s);
    return cache_[s];
  }

  // Bricks come in z order (accel/pipeline.cpp), and a brick with its one-sample halo
  // spans at most three slabs: three cached slabs keep every leaf loaded once.
  static constexpr std::size_t kCachedSlabs = 3;

  std::string path_;
  VolumeInfo info_;
  std::optional<BrickRanges> ranges_;
  std::vector<Slab> slabs_;
  GridKind kind_ = GridKind::Float;
  Coord offset_{0, 0, 0};  // index of sample (0, 0, 0)
  mutable openvdb::io::File file_;
  mutable std::mutex mutex_;
  mutable std::vector<openvdb::GridBase::ConstPtr> cache_;
  mutable std::list<std::size_t> lru_;
};

}  // namespace

std::unique_ptr<VolumeSource> open_vdb_source(const std::string& path, const ReadOptions& options) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
  if (S_ISDIR(st.st_mode)) fail(ErrorCode::IoError, path, "cannot read: is a directory");
  LayoutCheck(path).run();
  openvdb::initialize();
  try {
    return std::make_unique<VdbSource>(path, options);
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const openvdb::Exception& e) {
    fail(ErrorCode::InvalidInput, path, "not a valid OpenVDB file: " + vdb::one_line(e.what()));
  } catch (const std::exception& e) {
    fail(ErrorCode::InvalidInput, path, "not a valid OpenVDB file: " + vdb::one_line(e.what()));
  }
}

}  // namespace eg::io
