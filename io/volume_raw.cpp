// Headerless raw volumes. Without options, dims and type come from an Open SciVis style
// name NAME_XxYxZ_TYPE.raw[.gz] (e.g. silicium_98x34x34_uint8.raw.gz, x fastest).
#include <optional>

#include "io/volume_error.h"
#include "io/volume_formats.h"
#include "io/volume_header.h"

namespace eg::io {

namespace {

struct NameHints {
  std::optional<Dims> dims;
  std::optional<std::string> type;  // checked only if used: options may override it
};

// "XxYxZ" -> dims (the numbers may be zero or negative: volume_bytes reports that).
std::optional<Dims> parse_dims_token(const std::string& token) {
  Dims d{};
  std::size_t begin = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t end = axis < 2 ? token.find_first_of("xX", begin) : token.size();
    if (end == std::string::npos) return std::nullopt;
    const auto v = parse_int(std::string_view(token).substr(begin, end - begin));
    if (!v) return std::nullopt;
    d[axis] = *v;
    begin = end + 1;
  }
  return d;
}

NameHints parse_name(const std::string& path) {
  std::string stem = path.substr(path.rfind('/') + 1);  // npos + 1 == 0
  for (const char* ext : {".gz", ".raw"})
    if (ends_with_nocase(stem, ext)) stem.resize(stem.size() - std::string_view(ext).size());
  const std::size_t type_sep = stem.rfind('_');
  if (type_sep == std::string::npos || type_sep == 0) return {};
  const std::size_t dims_sep = stem.rfind('_', type_sep - 1);
  const std::size_t dims_begin = dims_sep == std::string::npos ? 0 : dims_sep + 1;
  NameHints hints;
  hints.dims = parse_dims_token(stem.substr(dims_begin, type_sep - dims_begin));
  if (hints.dims) hints.type = stem.substr(type_sep + 1);  // a type only counts next to dims
  return hints;
}

}  // namespace

VolumeFile describe_raw_volume(const std::string& path, const ReadOptions& options, Compression compression) {
  if (options.dims && ((*options.dims)[0] <= 0 || (*options.dims)[1] <= 0 || (*options.dims)[2] <= 0))
    throw Error(ErrorCode::InvalidArgument,
                "dims must be positive, got " + std::to_string((*options.dims)[0]) + " x " +
                    std::to_string((*options.dims)[1]) + " x " + std::to_string((*options.dims)[2]));
  const NameHints hints = parse_name(path);
  const std::optional<Dims> dims = options.dims ? options.dims : hints.dims;
  if (!dims || (!options.type && !hints.type))
    fail(ErrorCode::InvalidInput, path,
         "raw file without dims and type: pass --dims X Y Z and --type T, or name it NAME_XxYxZ_TYPE.raw");
  VolumeFile file;
  file.info.dims = *dims;
  file.info.type = options.type ? *options.type : voxel_type_or_fail(path, *hints.type);
  file.payload.path = path;
  file.payload.compression = compression;
  file.payload.exact = true;  // a size mismatch means the dims or type are wrong
  return file;
}

}  // namespace eg::io
