// The per-format volume headers behind eg::read_volume (io/volume_reader.cpp), the slab
// reader (io/volume_slabs.h) and the raw box source (io/raw_source.cpp): each format says
// what its file holds (VolumeInfo) and where the voxels are (Payload); reading them is
// shared (io/volume_payload.h).
#pragma once

#include <string>

#include "edgegroups/edgegroups.h"
#include "io/volume_payload.h"

namespace eg::io {

// A volume file as its header (or name) describes it.
struct VolumeFile {
  VolumeInfo info;
  Payload payload;
};

// Headerless .raw / .raw.gz: dims and type from options, else from the file name.
VolumeFile describe_raw_volume(const std::string& path, const ReadOptions& options, Compression compression);
// .nrrd (attached) and .nhdr (detached); options.allow_external_data as in ReadOptions.
VolumeFile describe_nrrd_volume(const std::string& path, const ReadOptions& options);
// .mhd and .mha (MetaImage).
VolumeFile describe_mhd_volume(const std::string& path, const ReadOptions& options);

// Picks the format by extension (.raw, .raw.gz, .nrrd, .nhdr, .mhd, .mha), applies the
// caller's spacing and origin overrides and checks the geometry: everything read_volume
// does but reading the voxels. Throws Error as read_volume does.
VolumeFile describe_volume(const std::string& path, const ReadOptions& options);

}  // namespace eg::io
