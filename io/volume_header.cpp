#include "io/volume_header.h"

#include <cctype>
#include <cerrno>
#include <algorithm>
#include <charconv>

#include "io/volume_error.h"

namespace eg::io {

HeaderReader::HeaderReader(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) fail(ErrorCode::IoError, path, "cannot open: " + errno_text(errno));
}

HeaderReader::~HeaderReader() { std::fclose(file_); }

std::optional<std::string> HeaderReader::next_line() {
  std::string line;
  int c = 0;
  while ((c = std::getc(file_)) != EOF) {
    if (++offset_ > kMaxHeaderBytes)
      fail(ErrorCode::InvalidInput, path_, "header is longer than 1 MiB: not a volume header");
    if (c == '\n') break;
    line += static_cast<char>(c);
  }
  if (c == EOF) {
    if (std::ferror(file_)) fail(ErrorCode::IoError, path_, "read error: " + errno_text(errno));
    if (line.empty()) return std::nullopt;
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::string to_lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

bool ends_with_nocase(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && to_lower(s.substr(s.size() - suffix.size())) == to_lower(suffix);
}

std::vector<std::string> split_words(std::string_view s) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t b = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > b) words.emplace_back(s.substr(b, i - b));
  }
  return words;
}

namespace {
// from_chars on the trimmed text, which must be consumed entirely ("+" allowed).
template <class T>
std::optional<T> parse_number(std::string_view s) {
  const std::string t = trim(s);
  const char* b = t.data();
  const char* e = t.data() + t.size();
  if (b != e && *b == '+') ++b;
  T value{};
  const auto [end, ec] = std::from_chars(b, e, value);
  if (ec != std::errc() || end != e || b == e) return std::nullopt;
  return value;
}
}  // namespace

std::optional<std::int64_t> parse_int(std::string_view s) { return parse_number<std::int64_t>(s); }
std::optional<double> parse_double(std::string_view s) { return parse_number<double>(s); }

std::optional<std::vector<double>> parse_doubles(std::string_view s) {
  std::vector<double> values;
  for (const std::string& w : split_words(s)) {
    const auto v = parse_double(w);
    if (!v) return std::nullopt;
    values.push_back(*v);
  }
  return values;
}

namespace {
// Whether a relative name stays inside its directory, component by component.
bool stays_inside(std::string_view name) {
  int depth = 0;
  std::size_t i = 0;
  while (i <= name.size()) {
    const std::size_t slash = std::min(name.find('/', i), name.size());
    const std::string_view part = name.substr(i, slash - i);
    if (part == "..") {
      if (--depth < 0) return false;
    } else if (!part.empty() && part != ".") {
      ++depth;
    }
    i = slash + 1;
  }
  return true;
}
}  // namespace

std::string data_file_path(const std::string& header_path, const std::string& name, bool allow_external,
                           const char* field) {
  const bool absolute = !name.empty() && name.front() == '/';
  if (!allow_external && (absolute || !stays_inside(name)))
    fail(ErrorCode::InvalidInput, header_path,
         std::string(field) + " '" + excerpt(name) + "' is " + (absolute ? "an absolute path" : "outside the header's directory") +
             " (pass --allow-external-data to read it)");
  if (absolute) return name;
  const std::size_t slash = header_path.rfind('/');
  return slash == std::string::npos ? name : header_path.substr(0, slash + 1) + name;
}

VoxelType voxel_type_or_fail(const std::string& path, const std::string& name) {
  static const std::string kTypes = "uint8, int8, uint16, int16, uint32, int32, float32 or float64";
  if (auto t = parse_voxel_type(name)) return *t;
  static const char* const kKnownUnsupported[] = {"int64",
                                                  "int64_t",
                                                  "uint64",
                                                  "uint64_t",
                                                  "longlong",
                                                  "long long",
                                                  "long long int",
                                                  "signed long long",
                                                  "signed long long int",
                                                  "ulonglong",
                                                  "unsigned long long",
                                                  "unsigned long long int",
                                                  "block",
                                                  "float16"};
  const std::string key = to_lower(trim(name));
  for (const char* u : kKnownUnsupported)
    if (key == u)
      fail(ErrorCode::Unsupported, path,
           "voxel type '" + excerpt(name) + "' is not supported (supported: " + kTypes + ")");
  fail(ErrorCode::InvalidInput, path, "unknown voxel type '" + excerpt(name) + "' (expected " + kTypes + ")");
}

}  // namespace eg::io
