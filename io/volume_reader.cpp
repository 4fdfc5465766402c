// eg::read_volume: picks the reader by file extension, then applies the caller's spacing
// and origin overrides and checks the geometry the file gave.
#include <sys/stat.h>

#include <cerrno>
#include <cmath>

#include "io/volume_error.h"
#include "io/volume_formats.h"
#include "io/volume_header.h"

namespace eg {

namespace {

bool valid_spacing(const Vec3& s) {
  for (double v : s)
    if (!std::isfinite(v) || v <= 0) return false;
  return true;
}

bool valid_origin(const Vec3& o) {
  for (double v : o)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string vec_text(const Vec3& v) {
  return std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]);
}

Volume read_by_extension(const std::string& path, const ReadOptions& options) {
  using io::ends_with_nocase;
  if (ends_with_nocase(path, ".raw.gz")) return io::read_raw_volume(path, options, io::Compression::Deflate);
  if (ends_with_nocase(path, ".raw")) return io::read_raw_volume(path, options, io::Compression::None);
  if (ends_with_nocase(path, ".nrrd") || ends_with_nocase(path, ".nhdr")) return io::read_nrrd_volume(path);
  if (ends_with_nocase(path, ".mhd") || ends_with_nocase(path, ".mha")) return io::read_mhd_volume(path);
  io::fail(ErrorCode::Unsupported, path,
           "unknown volume format (expected .raw, .raw.gz, .nrrd, .nhdr, .mhd or .mha)");
}

}  // namespace

Volume read_volume(const std::string& path, const ReadOptions& options) {
  if (options.spacing && !valid_spacing(*options.spacing))
    throw Error(ErrorCode::InvalidArgument,
                "spacing must be finite and positive, got " + vec_text(*options.spacing));
  if (options.origin && !valid_origin(*options.origin))
    throw Error(ErrorCode::InvalidArgument, "origin must be finite, got " + vec_text(*options.origin));
  // A missing file is reported as such, whatever its extension.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    io::fail(ErrorCode::IoError, path, "cannot open: " + io::errno_text(errno));
  if (S_ISDIR(st.st_mode)) io::fail(ErrorCode::IoError, path, "cannot read: is a directory");

  Volume volume = read_by_extension(path, options);
  if (options.spacing) volume.spacing = *options.spacing;
  if (options.origin) volume.origin = *options.origin;
  if (!valid_spacing(volume.spacing))
    io::fail(ErrorCode::InvalidInput, path,
             "spacing must be finite and positive, got " + vec_text(volume.spacing));
  if (!valid_origin(volume.origin))
    io::fail(ErrorCode::InvalidInput, path, "origin must be finite, got " + vec_text(volume.origin));
  return volume;
}

}  // namespace eg
