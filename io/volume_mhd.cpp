// MetaImage volumes (ITK): "Key = Value" header lines ending with ElementDataFile, which
// is LOCAL (data follows the header, usually .mha) or a file name (usually .mhd).
#include <cmath>
#include <map>
#include <optional>

#include "io/volume_error.h"
#include "io/volume_formats.h"
#include "io/volume_header.h"

namespace eg::io {

namespace {

struct MhdHeader {
  std::map<std::string, std::string> fields;  // lower-case key -> value
  std::int64_t data_offset = 0;               // after the ElementDataFile line
};

MhdHeader read_header(const std::string& path) {
  HeaderReader reader(path);
  MhdHeader h;
  int line_no = 0;
  while (const auto line = reader.next_line()) {
    ++line_no;
    if (trim(*line).empty() || trim(*line)[0] == '#') continue;
    const std::size_t eq = line->find('=');
    if (eq == std::string::npos)
      fail(ErrorCode::InvalidInput, path,
           h.fields.empty()
               ? std::string("not a MetaImage header (expected 'Key = Value' lines)")
               : "malformed header line " + std::to_string(line_no) + ": '" + excerpt(*line) + "'");
    const std::string key = to_lower(trim(line->substr(0, eq)));
    h.fields[key] = trim(line->substr(eq + 1));
    if (key == "elementdatafile") {  // always the last field
      h.data_offset = reader.offset();
      return h;
    }
  }
  fail(ErrorCode::InvalidInput, path, "missing required field 'ElementDataFile'");
}

const std::string* find(const MhdHeader& h, const char* key) {
  const auto it = h.fields.find(key);
  return it == h.fields.end() ? nullptr : &it->second;
}

// The first of `keys` present (MetaImage has synonyms), or nullptr.
const std::string* find_any(const MhdHeader& h, std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (const std::string* v = find(h, k)) return v;
  return nullptr;
}

bool bool_field(const std::string& path, const MhdHeader& h, std::initializer_list<const char*> keys,
                bool fallback = false) {
  const std::string* v = find_any(h, keys);
  if (!v) return fallback;
  const std::string b = to_lower(*v);
  if (b == "true" || b == "1") return true;
  if (b == "false" || b == "0") return false;
  fail(ErrorCode::InvalidInput, path, std::string("bad boolean '") + excerpt(*v) + "' for " + *keys.begin());
}

std::vector<double> numbers(const std::string& path, const std::string& value, const char* key,
                            std::size_t count) {
  const auto v = parse_doubles(value);
  if (!v || v->size() != count)
    fail(ErrorCode::InvalidInput, path,
         std::string("bad ") + key + " '" + excerpt(value) + "' (expected " + std::to_string(count) +
             " numbers)");
  return *v;
}

Dims parse_dims(const std::string& path, const std::string& value) {
  const std::vector<std::string> words = split_words(value);
  Dims dims{};
  bool ok = words.size() == 3;
  for (std::size_t a = 0; ok && a < 3; ++a) {
    const auto n = parse_int(words[a]);
    ok = n.has_value();
    if (ok) dims[a] = *n;
  }
  if (!ok) fail(ErrorCode::InvalidInput, path, "bad DimSize '" + excerpt(value) + "' (expected 3 integers)");
  return dims;
}

VoxelType element_type(const std::string& path, const std::string& name) {
  static const std::map<std::string, VoxelType> kTypes = {
      {"met_uchar", VoxelType::UInt8},   {"met_char", VoxelType::Int8},     {"met_ushort", VoxelType::UInt16},
      {"met_short", VoxelType::Int16},   {"met_uint", VoxelType::UInt32},   {"met_int", VoxelType::Int32},
      {"met_ulong", VoxelType::UInt32},  {"met_long", VoxelType::Int32},  // 4 bytes in MetaIO
      {"met_float", VoxelType::Float32}, {"met_double", VoxelType::Float64}};
  const std::string key = to_lower(name);
  if (const auto it = kTypes.find(key); it != kTypes.end()) return it->second;
  // MetaIO types we lack (64-bit integers, strings, arrays, matrices).
  const bool known =
      key == "met_long_long" || key == "met_ulong_long" || key == "met_ascii_char" || key == "met_string" ||
      key == "met_float_matrix" || key == "met_other" || key == "met_none" ||
      (key.rfind("met_", 0) == 0 && key.size() > 10 && key.compare(key.size() - 6, 6, "_array") == 0);
  if (known)
    fail(ErrorCode::Unsupported, path,
         "ElementType '" + excerpt(name) +
             "' is not supported (use MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, "
             "MET_UINT, MET_INT, MET_FLOAT or MET_DOUBLE)");
  fail(ErrorCode::InvalidInput, path, "unknown ElementType '" + excerpt(name) + "'");
}

// Valid MetaImage features we do not read: other objects, other ranks, vector voxels,
// ASCII data.
void check_supported(const std::string& path, const MhdHeader& h) {
  if (const std::string* v = find(h, "objecttype"); v && to_lower(*v) != "image")
    fail(ErrorCode::Unsupported, path, "ObjectType '" + excerpt(*v) + "' is not an image");
  if (const std::string* v = find(h, "ndims"); v && trim(*v) != "3")
    fail(ErrorCode::Unsupported, path, "NDims " + excerpt(*v) + " (only 3-D volumes are supported)");
  if (const std::string* v = find(h, "elementnumberofchannels"); v && trim(*v) != "1")
    fail(ErrorCode::Unsupported, path,
         "ElementNumberOfChannels " + excerpt(*v) + " (only scalar volumes are supported)");
  if (!bool_field(path, h, {"binarydata"}, true))
    fail(ErrorCode::Unsupported, path, "ASCII data (BinaryData = False) is not supported");
}

// Spacing, origin and direction as ITK's MetaImageIO reads them: TransformMatrix holds
// the direction of index axis a in its numbers 3a..3a+2 (a column of the direction
// matrix); a direction that is not of unit length scales its axis, as it does in ITK's
// index-to-physical map. AnatomicalOrientation is only a label (ITK and VTK ignore it).
void parse_geometry(const std::string& path, const MhdHeader& h, VolumeInfo& v) {
  if (const std::string* s = find_any(h, {"elementspacing", "elementsize"})) {
    const auto x = numbers(path, *s, "ElementSpacing", 3);
    v.spacing = {x[0], x[1], x[2]};
  }
  if (const std::string* s = find_any(h, {"transformmatrix", "rotation", "orientation"})) {
    const std::vector<double> m = numbers(path, *s, "TransformMatrix", 9);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const double* d = &m[3 * axis];
      const double length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(length > 0) || !std::isfinite(length))
        fail(ErrorCode::InvalidInput, path,
             "TransformMatrix '" + excerpt(*s) + "' has a zero or non-finite direction for axis " + std::to_string(axis));
      v.spacing[axis] *= length;
      for (std::size_t r = 0; r < 3; ++r) v.direction[3 * r + axis] = d[r] / length;
    }
  }
  if (const std::string* s = find_any(h, {"offset", "origin", "position"})) {
    const auto x = numbers(path, *s, "Offset", 3);
    v.origin = {x[0], x[1], x[2]};
  }
}

// Where the voxels are and how they are stored: data file, compression, byte order.
Payload parse_payload(const std::string& path, const MhdHeader& h, const ReadOptions& options) {
  Payload payload;
  payload.compression = bool_field(path, h, {"compresseddata"}) ? Compression::Deflate : Compression::None;
  payload.big_endian = bool_field(path, h, {"binarydatabyteordermsb", "elementbyteordermsb"});
  const std::string& data_file = *find(h, "elementdatafile");
  const std::string data_key = to_lower(data_file);
  if (data_key == "list" || data_key.rfind("list ", 0) == 0 ||
      (data_file.find('%') != std::string::npos && split_words(data_file).size() > 1))
    fail(ErrorCode::Unsupported, path,
         "ElementDataFile '" + excerpt(data_file) + "' (data split over several files) is not supported");
  if (data_file.empty()) fail(ErrorCode::InvalidInput, path, "ElementDataFile is empty");
  const bool local = data_key == "local";
  payload.path = local ? path : data_file_path(path, data_file, options.allow_external_data, "ElementDataFile");
  payload.exact = payload.compression != Compression::None;  // inflating past DimSize means wrong sizes
  std::int64_t header_size = 0;  // bytes to skip in the data file; -1: the data is at its end
  if (const std::string* v = find(h, "headersize")) {
    const auto n = parse_int(*v);
    if (!n || *n < -1 || *n > (std::int64_t(1) << 62) ||
        (*n == -1 && payload.compression != Compression::None))
      fail(ErrorCode::InvalidInput, path, "bad HeaderSize '" + excerpt(*v) + "'");
    header_size = *n;
  }
  payload.offset = header_size == -1 ? kPayloadAtEnd : (local ? h.data_offset : 0) + header_size;
  return payload;
}

}  // namespace

VolumeFile describe_mhd_volume(const std::string& path, const ReadOptions& options) {
  const MhdHeader h = read_header(path);
  check_supported(path, h);
  const std::string* dim_size = find(h, "dimsize");
  if (!dim_size) fail(ErrorCode::InvalidInput, path, "missing required field 'DimSize'");
  const std::string* type_name = find(h, "elementtype");
  if (!type_name) fail(ErrorCode::InvalidInput, path, "missing required field 'ElementType'");
  VolumeFile file;
  file.info.dims = parse_dims(path, *dim_size);
  file.info.type = element_type(path, *type_name);
  parse_geometry(path, h, file.info);
  file.payload = parse_payload(path, h, options);
  volume_bytes(path, file.info.dims, file.info.type);  // bad sizes are the header's fault, not the data file's
  return file;
}

}  // namespace eg::io
