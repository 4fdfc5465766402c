// What the NRRD and MetaImage readers share: a bounded line reader for the text header
// (it also tells where the binary data after the header begins) and small text helpers.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "io/text_excerpt.h"  // excerpt(): header text in messages

namespace eg::io {

class HeaderReader {
 public:
  // A header longer than this is not a header: stop before reading a whole binary file.
  static constexpr std::int64_t kMaxHeaderBytes = std::int64_t(1) << 20;

  explicit HeaderReader(const std::string& path);  // throws Error(IoError)
  ~HeaderReader();
  HeaderReader(const HeaderReader&) = delete;
  HeaderReader& operator=(const HeaderReader&) = delete;

  // The next line without its "\n" or "\r\n"; nullopt at the end of the file. Throws
  // Error(InvalidInput) past kMaxHeaderBytes.
  std::optional<std::string> next_line();
  // Bytes consumed so far: after the last header line, where attached data begins.
  std::int64_t offset() const { return offset_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::int64_t offset_ = 0;
};

std::string trim(std::string_view s);
std::string to_lower(std::string_view s);
bool ends_with_nocase(std::string_view s, std::string_view suffix);
std::vector<std::string> split_words(std::string_view s);  // on blanks
// The whole string as a number (blanks around it allowed), or nullopt.
std::optional<std::int64_t> parse_int(std::string_view s);
std::optional<double> parse_double(std::string_view s);  // accepts nan and inf
// Blank-separated numbers ("1 0.5 2"), or nullopt if any word is not a number.
std::optional<std::vector<double>> parse_doubles(std::string_view s);

// A data file named in a header (`field` names the header field, for messages): a
// relative name is relative to the header's directory. An absolute name, or one whose
// ".." components leave that directory, throws Error(InvalidInput) unless
// allow_external is set (ReadOptions::allow_external_data): a header must not make us
// read any file it likes. The check is on the name (a symlink in the directory is
// followed).
std::string data_file_path(const std::string& header_path, const std::string& name, bool allow_external,
                           const char* field);

// parse_voxel_type, else throws naming `path`: Unsupported for valid types we lack (64-bit
// integers, NRRD "block"), InvalidInput for names nobody knows.
VoxelType voxel_type_or_fail(const std::string& path, const std::string& name);

}  // namespace eg::io
