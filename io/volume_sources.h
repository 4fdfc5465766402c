// The VolumeSource implementations behind eg::open_volume_source and eg::view_source
// (io/volume_source.cpp): raw-encoded files read in place (io/raw_source.cpp), OpenVDB
// files (io/vdb_volume.h) and caller memory.
#pragma once

#include <memory>

#include "edgegroups/edgegroups.h"
#include "io/volume_formats.h"

namespace eg::io {

// Boxes read with pread from an uncompressed payload (a .raw file, or a raw-encoded
// NRRD/MetaImage file), byte-swapped when the file is big-endian. Checks the file size
// at once: too short -> Error(InvalidInput). A compressed payload -> Error(Unsupported).
std::unique_ptr<VolumeSource> open_raw_source(const std::string& path, const VolumeFile& file);

// The size of the box [lo, hi]; throws Error(InvalidArgument) unless lo <= hi and both
// are inside info.dims.
Dims checked_box(const VolumeInfo& info, const Dims& lo, const Dims& hi);

}  // namespace eg::io
