// The two VolumeSources behind open_vdb_source (io/vdb_source.cpp), over a file whose
// layout was checked and whose grid descriptors were read. Includes OpenVDB: only for
// io/vdb_*.cpp.
#pragma once

#include <memory>
#include <string>

#include "edgegroups/edgegroups.h"
#include "io/vdb_archive_reader.h"
#include "io/vdb_grid.h"
#include "io/volume_error.h"

namespace eg::io::vdb {

// A file from `edgegroups brick` (io/vdb_volume.h): one grid per tile, read whole on
// first use and kept in a cache of options.cache_bytes. `first` is grid 0's metadata.
std::unique_ptr<VolumeSource> open_tiled_source(const std::string& path, const ReadOptions& options,
                                                std::shared_ptr<const ArchiveReader> reader,
                                                const openvdb::GridBase& first);

// A plain file from another tool: its first scalar grid, with OpenVDB's delayed loading.
std::unique_ptr<VolumeSource> open_plain_source(const std::string& path, const ReadOptions& options,
                                                const ArchiveReader& reader);

// Runs f, turning what OpenVDB throws while reading `path` into Error(InvalidInput).
template <class F>
decltype(auto) reading(const std::string& path, F&& f) {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    fail(ErrorCode::InvalidInput, path, "corrupt OpenVDB data: " + one_line(e.what()));
  }
}

}  // namespace eg::io::vdb
