// open_vdb_source: reads a .vdb file's grid descriptors (after the layout check of
// io/vdb_validate.h) and opens the tiled source (a file from `edgegroups brick`) or the
// plain one (any other tool's file).
#include <sys/stat.h>

#include <cerrno>

#include "engine/orientation.h"
#include "io/vdb_sources.h"
#include "io/vdb_volume.h"
#include "io/volume_error.h"

namespace eg::io {

std::unique_ptr<VolumeSource> open_vdb_source(const std::string& path, const ReadOptions& options) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
  if (S_ISDIR(st.st_mode)) fail(ErrorCode::IoError, path, "cannot read: is a directory");
  if (!S_ISREG(st.st_mode)) fail(ErrorCode::IoError, path, "cannot read: not a regular file");
  vdb::initialize();
  try {
    auto reader = std::make_shared<const vdb::ArchiveReader>(path);
    if (reader->grids().empty()) fail(ErrorCode::InvalidInput, path, "the OpenVDB file holds no grid");
    const openvdb::GridBase::Ptr first = reader->read_metadata(0);
    // A grid named explicitly is read as an ordinary grid, even one tile of our files.
    std::unique_ptr<VolumeSource> source =
        options.grid.empty() && first->getMetadata<openvdb::Int32Metadata>(vdb::kFormatKey)
            ? vdb::open_tiled_source(path, options, std::move(reader), *first)
            : vdb::open_plain_source(path, options, *reader);
    const VolumeInfo& info = source->info();
    if (const auto problem = placement_problem(info.dims, info.spacing, info.origin, info.direction))
      fail(options.spacing || options.origin ? ErrorCode::InvalidArgument : ErrorCode::InvalidInput, path, *problem);
    return source;
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {  // openvdb::Exception and what the standard library throws
    fail(ErrorCode::InvalidInput, path, "not a valid OpenVDB file: " + vdb::one_line(e.what()));
  }
}

}  // namespace eg::io
