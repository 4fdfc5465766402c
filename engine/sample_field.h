// The samples of a grid behind a virtual interface: the Field of engine/vertex_placement.h
// for code that must not be a template over where the samples live. The repair pass
// (engine/repair.h) takes one, so the same compiled pass runs on a volume in memory and,
// out of core, on a field backed by a cache of bricks.
#pragma once

#include <cstdint>
#include <memory>

#include "edgegroups/edgegroups.h"

namespace eg {

// All coordinates are global sample indices of the whole grid. Implementations must be
// safe to call from several threads at once, and must answer for every sample the
// caller asks for (the repair pass reads only the cells around the vertices it visits
// and the central-difference neighbours of their edges' samples).
class SampleField {
 public:
  virtual ~SampleField() = default;
  virtual double value(std::int64_t x, std::int64_t y, std::int64_t z) const = 0;
  virtual Dims dims() const = 0;  // the whole grid, for the gradients' boundary rule
  virtual Vec3 spacing() const = 0;
  virtual Vec3 origin() const = 0;
  virtual VoxelType type() const = 0;  // of the samples (their placement precision)
};

// The samples of a whole grid in memory (the view must outlive the field).
std::unique_ptr<SampleField> view_sample_field(const VolumeView& view);

}  // namespace eg
