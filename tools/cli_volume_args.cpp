#include "tools/cli_volume_args.h"

#include <cctype>
#include <cmath>

#include "io/text_excerpt.h"

namespace eg::cli {

std::vector<CLI::Option*> add_volume_options(CLI::App* cmd, VolumeArgs& a) {
  return {
      cmd->add_option("--dims", a.dims, "Dimensions X Y Z of a raw file (overrides the file name)")->expected(3),
      cmd->add_option("--type", a.type, "Voxel type of a raw file: uint8, int8, uint16, int16, uint32, int32, float32, float64"),
      cmd->add_option("--spacing", a.spacing, "Sample spacing SX SY SZ in world units (overrides the file's)")->expected(3),
      cmd->add_option("--origin", a.origin, "World position OX OY OZ of sample (0,0,0) (overrides the file's)")->expected(3),
      cmd->add_option("--grid", a.grid, "The grid of a .vdb file to read, by name (needed when it has several scalar grids)"),
      cmd->add_flag("--allow-external-data", a.allow_external_data,
                    "Let a NRRD or MetaImage header name a data file outside its own directory (an absolute\n"
                    "path, or one with '..' leaving it); refused by default"),
  };
}

ReadOptions read_options(const VolumeArgs& a) {
  ReadOptions o;
  if (!a.dims.empty()) o.dims = Dims{a.dims[0], a.dims[1], a.dims[2]};
  if (!a.type.empty()) {
    o.type = parse_voxel_type(a.type);
    if (!o.type)
      throw Error(ErrorCode::InvalidArgument, "unknown voxel type '" + a.type +
                                                  "' (use uint8, int8, uint16, int16, uint32, int32, float32, float64)");
  }
  if (!a.spacing.empty()) o.spacing = Vec3{a.spacing[0], a.spacing[1], a.spacing[2]};
  if (!a.origin.empty()) o.origin = Vec3{a.origin[0], a.origin[1], a.origin[2]};
  o.grid = a.grid;
  o.allow_external_data = a.allow_external_data;
  return o;
}

double finite_isovalue(const char* flag, const std::string& text) {
  double value = NAN;  // stays NaN unless the whole text is a number
  std::size_t used = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  while (used > 0 && used < text.size() && std::isspace(static_cast<unsigned char>(text[used]))) ++used;
  if (used != text.size() || !std::isfinite(value))
    throw Error(ErrorCode::InvalidArgument,
                std::string(flag) + " must be a finite number, got '" + io::excerpt(text) + "'");
  return value;
}

}  // namespace eg::cli
