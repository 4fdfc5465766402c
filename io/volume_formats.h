// The per-format volume readers behind eg::read_volume (io/volume_reader.cpp), which
// picks one by file extension and then applies the spacing and origin overrides.
#pragma once

#include <string>

#include "edgegroups/edgegroups.h"
#include "io/volume_payload.h"

namespace eg::io {

// Headerless .raw / .raw.gz: dims and type from options, else from the file name.
Volume read_raw_volume(const std::string& path, const ReadOptions& options, Compression compression);
// .nrrd (attached) and .nhdr (detached).
Volume read_nrrd_volume(const std::string& path);
// .mhd and .mha (MetaImage).
Volume read_mhd_volume(const std::string& path);

}  // namespace eg::io
