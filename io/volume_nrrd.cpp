// NRRD volumes (http://teem.sourceforge.net/nrrd/format.html): .nrrd with the data after
// the header, or .nhdr with a "data file". 3-D scalar volumes, on any grid "space
// directions" describe.
#include <cctype>
#include <cmath>
#include <map>
#include <optional>

#include "io/volume_error.h"
#include "io/volume_formats.h"
#include "io/volume_header.h"

namespace eg::io {

namespace {

struct NrrdHeader {
  std::map<std::string, std::string> fields;  // lower-case field name -> value
  std::int64_t data_offset = 0;               // end of the header: attached data starts here
};

NrrdHeader read_header(const std::string& path) {
  HeaderReader reader(path);
  const auto magic = reader.next_line();
  if (!magic || magic->size() != 8 || magic->compare(0, 7, "NRRD000") != 0 ||
      !std::isdigit(static_cast<unsigned char>((*magic)[7])))
    fail(ErrorCode::InvalidInput, path,
         "not a NRRD file (bad magic: the first line must be NRRD0001..NRRD0005)");
  NrrdHeader h;
  int line_no = 1;
  while (const auto line = reader.next_line()) {
    ++line_no;
    if (line->empty()) break;  // a blank line ends the header
    if ((*line)[0] == '#') continue;
    const std::size_t colon = line->find(':');
    if (colon == std::string::npos)
      fail(ErrorCode::InvalidInput, path,
           "malformed header line " + std::to_string(line_no) + ": '" + excerpt(*line) + "'");
    if (colon + 1 < line->size() && (*line)[colon + 1] == '=') continue;  // "key:=value" pairs: not ours
    std::string key = to_lower(trim(line->substr(0, colon)));
    if (key == "datafile") key = "data file";
    h.fields[key] = trim(line->substr(colon + 1));
    // The LIST form puts file names on the following lines: stop before misreading them.
    if (key == "data file" && to_lower(h.fields[key]) == "list")
      fail(ErrorCode::Unsupported, path,
           "'data file: LIST' (data split over several files) is not supported");
  }
  h.data_offset = reader.offset();
  return h;
}

const std::string* find(const NrrdHeader& h, const char* key) {
  const auto it = h.fields.find(key);
  return it == h.fields.end() ? nullptr : &it->second;
}

const std::string& require(const std::string& path, const NrrdHeader& h, const char* key) {
  if (const std::string* v = find(h, key)) return *v;
  fail(ErrorCode::InvalidInput, path, std::string("missing required field '") + key + "'");
}

std::int64_t int_field(const std::string& path, const std::string& value, const char* key) {
  if (const auto v = parse_int(value)) return *v;
  fail(ErrorCode::InvalidInput, path, std::string("bad '") + key + "' value '" + excerpt(value) + "'");
}

// "(1,0,0) none (0, 2.5, 0)" -> one entry per axis, nullopt for "none".
std::vector<std::optional<std::vector<double>>> parse_vectors(const std::string& path,
                                                              const std::string& value, const char* key) {
  std::vector<std::optional<std::vector<double>>> vectors;
  const auto bad = [&] {
    fail(ErrorCode::InvalidInput, path, std::string("malformed '") + key + "': '" + excerpt(value) + "'");
  };
  std::size_t i = 0;
  while ((i = value.find_first_not_of(" \t", i)) != std::string::npos) {
    if (value.compare(i, 4, "none") == 0) {
      vectors.emplace_back();
      i += 4;
      continue;
    }
    const std::size_t close = value.find(')', i);
    if (value[i] != '(' || close == std::string::npos) bad();
    std::vector<double> v;
    std::size_t b = i + 1;
    while (b <= close) {
      const std::size_t e = std::min(value.find(',', b), close);
      const auto x = parse_double(value.substr(b, e - b));
      if (!x) bad();
      v.push_back(*x);
      b = e + 1;
    }
    vectors.emplace_back(std::move(v));
    i = close + 1;
  }
  return vectors;
}

// Spacing and direction from "space directions": each spatial axis's vector, its length
// the spacing and its unit vector the direction (flipped, permuted and oblique grids
// alike; the vectors are in the file's space, kept as they are, as teem does).
void geometry_from_directions(const std::string& path, const std::vector<std::optional<std::vector<double>>>& dirs,
                              VolumeInfo& v) {
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const auto& d = dirs[axis];
    if (!d) fail(ErrorCode::InvalidInput, path, "'space directions' says 'none' for a spatial axis");
    if (d->size() != 3)
      fail(ErrorCode::Unsupported, path,
           "'space directions' in a " + std::to_string(d->size()) + "-D space (only 3-D)");
    const double length = std::sqrt((*d)[0] * (*d)[0] + (*d)[1] * (*d)[1] + (*d)[2] * (*d)[2]);
    if (!(length > 0) || !std::isfinite(length))
      fail(ErrorCode::InvalidInput, path, "'space directions' has a zero or non-finite vector for axis " + std::to_string(axis));
    v.spacing[axis] = length;
    for (std::size_t r = 0; r < 3; ++r) v.direction[3 * r + axis] = (*d)[r] / length;
  }
}

Compression parse_encoding(const std::string& path, const std::string* value) {
  const std::string e = value ? to_lower(*value) : "raw";
  if (e == "raw") return Compression::None;
  if (e == "gzip" || e == "gz") return Compression::Deflate;
  for (const char* known : {"ascii", "text", "txt", "hex", "bzip2", "bz2", "zrl"})
    if (e == known)
      fail(ErrorCode::Unsupported, path,
           "encoding '" + excerpt(*value) + "' is not supported (use raw or gzip)");
  fail(ErrorCode::InvalidInput, path, "unknown encoding '" + excerpt(*value) + "'");
}

// The axes: 3, or 4 with a first axis of size 1 (a one-component "vector" volume), which
// is dropped; `first` is the index of the first spatial axis.
struct Axes {
  std::int64_t dimension = 3;
  std::size_t first = 0;
  Dims dims{};
};

Axes parse_axes(const std::string& path, const NrrdHeader& h) {
  Axes a;
  a.dimension = int_field(path, require(path, h, "dimension"), "dimension");
  const std::vector<std::string> words = split_words(require(path, h, "sizes"));
  if (static_cast<std::int64_t>(words.size()) != a.dimension)
    fail(ErrorCode::InvalidInput, path,
         "'sizes' has " + std::to_string(words.size()) + " values for dimension " +
             std::to_string(a.dimension));
  std::vector<std::int64_t> sizes;
  for (const std::string& w : words) sizes.push_back(int_field(path, w, "sizes"));
  const bool drop_first = a.dimension == 4 && sizes[0] == 1;
  if (a.dimension != 3 && !drop_first)
    fail(ErrorCode::Unsupported, path,
         "dimension " + std::to_string(a.dimension) + " (only 3-D scalar volumes are supported)");
  a.first = drop_first ? 1 : 0;
  a.dims = {sizes[a.first], sizes[a.first + 1], sizes[a.first + 2]};
  return a;
}

// Spacing from "space directions" or else "spacings"; origin from "space origin".
void parse_geometry(const std::string& path, const NrrdHeader& h, const Axes& axes, VolumeInfo& v) {
  if (const std::string* s = find(h, "space directions")) {
    const auto dirs = parse_vectors(path, *s, "space directions");
    if (static_cast<std::int64_t>(dirs.size()) != axes.dimension)
      fail(ErrorCode::InvalidInput, path,
           "'space directions' has " + std::to_string(dirs.size()) + " entries for dimension " +
               std::to_string(axes.dimension));
    if (axes.first == 1 && dirs[0])
      fail(ErrorCode::InvalidInput, path, "'space directions' gives a vector for the non-spatial first axis");
    geometry_from_directions(path, {dirs.begin() + static_cast<long>(axes.first), dirs.end()}, v);
  } else if (const std::string* s = find(h, "spacings")) {
    const auto values = parse_doubles(*s);
    if (!values || static_cast<std::int64_t>(values->size()) != axes.dimension)
      fail(ErrorCode::InvalidInput, path, "bad 'spacings' value '" + excerpt(*s) + "'");
    for (std::size_t a = 0; a < 3; ++a) {
      const double x = (*values)[axes.first + a];
      v.spacing[a] = std::isnan(x) ? 1.0 : std::fabs(x);  // nan: unknown
      if (x < 0) v.direction[4 * a] = -1.0;                 // a negative spacing runs the axis backwards
    }
  }
  if (const std::string* s = find(h, "space origin")) {
    const auto o = parse_vectors(path, *s, "space origin");
    if (o.size() != 1 || !o[0] || o[0]->size() != 3)
      fail(ErrorCode::InvalidInput, path,
           "bad 'space origin' value '" + excerpt(*s) + "' (expected (x,y,z))");
    v.origin = {(*o[0])[0], (*o[0])[1], (*o[0])[2]};
  }
}

// Where the voxels are and how they are stored: data file, encoding, endian, byte skip.
Payload parse_payload(const std::string& path, const NrrdHeader& h, const ReadOptions& options) {
  Payload payload;
  payload.compression = parse_encoding(path, find(h, "encoding"));
  if (const std::string* v = find(h, "endian")) {
    const std::string e = to_lower(*v);
    if (e != "little" && e != "big")
      fail(ErrorCode::InvalidInput, path, "bad 'endian' value '" + excerpt(*v) + "'");
    payload.big_endian = e == "big";
  }
  if (const std::string* v = find(h, "line skip"); v && int_field(path, *v, "line skip") != 0)
    fail(ErrorCode::Unsupported, path, "'line skip' is not supported");
  const std::string* skip_text = find(h, "byte skip");
  const std::int64_t byte_skip = skip_text ? int_field(path, *skip_text, "byte skip") : 0;
  if (byte_skip < -1 || byte_skip > (std::int64_t(1) << 62) ||
      (byte_skip == -1 && payload.compression != Compression::None))
    fail(ErrorCode::InvalidInput, path,
         "bad 'byte skip' value " + std::to_string(byte_skip) + " (-1 is for raw encoding only)");

  const std::string* data_file = find(h, "data file");
  if (!data_file && ends_with_nocase(path, ".nhdr"))
    fail(ErrorCode::InvalidInput, path, "missing required field 'data file' in a detached header");
  if (data_file && data_file->find('%') != std::string::npos && split_words(*data_file).size() > 1)
    fail(ErrorCode::Unsupported, path,
         "a 'data file' pattern (data split over several files) is not supported");
  payload.path = data_file ? data_file_path(path, *data_file, options.allow_external_data, "'data file'") : path;
  payload.exact = payload.compression != Compression::None;  // inflating past the sizes means wrong sizes
  const std::int64_t base = data_file ? 0 : h.data_offset;
  if (payload.compression == Compression::None) {
    payload.offset = byte_skip == -1 ? kPayloadAtEnd : base + byte_skip;
  } else {
    payload.offset = base;
    payload.skip = byte_skip;  // NRRD skips bytes of the decompressed data
  }
  return payload;
}

}  // namespace

VolumeFile describe_nrrd_volume(const std::string& path, const ReadOptions& options) {
  const NrrdHeader h = read_header(path);
  const Axes axes = parse_axes(path, h);
  VolumeFile file;
  file.info.dims = axes.dims;
  file.info.type = voxel_type_or_fail(path, require(path, h, "type"));
  parse_geometry(path, h, axes, file.info);
  file.payload = parse_payload(path, h, options);
  volume_bytes(path, file.info.dims, file.info.type);  // bad sizes are the header's fault, not the data file's
  return file;
}

}  // namespace eg::io
