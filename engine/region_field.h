// A region of a grid seen as a grid of its own, for the repair pass on a mesh that was
// extracted over that region only (a box with its margin). The pass needs every cell
// around the vertices it visits, and refuses a mesh that lacks a cell's triangles; on
// the region's grid the cells beyond its faces do not exist, as on a volume's boundary.
// Keys are re-encoded for the region (engine/grid_keys.h), which keeps their order; the
// region starts at even sample indices, which keeps the pass's colour classes (axis and
// coordinate parities): the pass then decides as on the whole grid, except within a
// cell or two of the region's faces (one-sided gradients, fewer cells around an edge),
// which the box's margin keeps away from the box.
#pragma once

#include <cstdint>

#include "edgegroups/edgegroups.h"
#include "engine/sample_field.h"

namespace eg {

class RegionField final : public SampleField {
 public:
  // The samples [lo, hi] (inclusive) of `field`, which must outlive this one; lo even.
  RegionField(const SampleField& field, const Dims& lo, const Dims& hi);

  double value(std::int64_t x, std::int64_t y, std::int64_t z) const override {
    return field_.value(x + lo_[0], y + lo_[1], z + lo_[2]);
  }
  Dims dims() const override { return dims_; }
  Vec3 spacing() const override { return field_.spacing(); }
  Vec3 origin() const override { return origin_; }
  VoxelType type() const override { return field_.type(); }

  // Edge keys and cell ids of the whole grid (`grid`) to the region's, in place.
  void to_region(Buffer<std::uint64_t>& vertex_edges, Buffer<std::uint64_t>& triangle_cells, const Dims& grid) const;
  // A cell range of the whole grid in the region's indices.
  Dims local(const Dims& p) const { return {p[0] - lo_[0], p[1] - lo_[1], p[2] - lo_[2]}; }

 private:
  const SampleField& field_;
  Dims lo_, dims_;
  Vec3 origin_;
};

}  // namespace eg
