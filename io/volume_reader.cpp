// eg::read_volume and io::describe_volume: pick the format by file extension, then apply
// the caller's spacing and origin overrides and check the geometry the file gave.
#include <sys/stat.h>

#include <cerrno>
#include <cfloat>
#include <cmath>

#include "engine/orientation.h"
#include "io/volume_error.h"
#include "io/volume_formats.h"
#include "io/volume_header.h"

namespace eg {

namespace {

bool valid_origin(const Vec3& o) {
  for (double v : o)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string vec_text(const Vec3& v) {
  return std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]);
}

io::VolumeFile describe_by_extension(const std::string& path, const ReadOptions& options) {
  using io::ends_with_nocase;
  if (ends_with_nocase(path, ".raw.gz")) return io::describe_raw_volume(path, options, io::Compression::Deflate);
  if (ends_with_nocase(path, ".raw")) return io::describe_raw_volume(path, options, io::Compression::None);
  if (ends_with_nocase(path, ".nrrd") || ends_with_nocase(path, ".nhdr")) return io::describe_nrrd_volume(path, options);
  if (ends_with_nocase(path, ".mhd") || ends_with_nocase(path, ".mha")) return io::describe_mhd_volume(path, options);
  io::fail(ErrorCode::Unsupported, path,
           "unknown volume format (expected .raw, .raw.gz, .nrrd, .nhdr, .mhd or .mha)");
}

}  // namespace

namespace io {

VolumeFile describe_volume(const std::string& path, const ReadOptions& options) {
  // Bad overrides are refused before the file is opened (the placement is checked again
  // with the file's dims below).
  if (options.spacing)
    if (const auto problem = placement_problem({1, 1, 1}, *options.spacing, {0, 0, 0}, kIdentity))
      throw Error(ErrorCode::InvalidArgument, *problem);
  if (options.origin && !valid_origin(*options.origin))
    throw Error(ErrorCode::InvalidArgument, "origin must be finite, got " + vec_text(*options.origin));
  // A missing file is reported as such, whatever its extension.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
  if (S_ISDIR(st.st_mode)) fail(ErrorCode::IoError, path, "cannot read: is a directory");
  if (!S_ISREG(st.st_mode)) fail(ErrorCode::IoError, path, "cannot read: not a regular file");

  VolumeFile file = describe_by_extension(path, options);
  VolumeInfo& info = file.info;
  if (options.spacing) info.spacing = *options.spacing;
  if (options.origin) info.origin = *options.origin;
  if (const auto problem = placement_problem(info.dims, info.spacing, info.origin, info.direction))
    fail(options.spacing || options.origin ? ErrorCode::InvalidArgument : ErrorCode::InvalidInput, path, *problem);
  return file;
}

}  // namespace io

Volume read_volume(const std::string& path, const ReadOptions& options) {
  return io::out_of_memory_is_input(path, [&] {
    const io::VolumeFile file = io::describe_volume(path, options);
    Volume volume;
    volume.dims = file.info.dims;
    volume.type = file.info.type;
    volume.spacing = file.info.spacing;
    volume.origin = file.info.origin;
    volume.direction = file.info.direction;
    io::read_payload(file.payload, volume, options.progress);
    return volume;
  });
}

}  // namespace eg
