// The small text parsers behind the command line and the headers: sizes ("512M"),
// voxel type and table names, header numbers and number lists, raw file names
// (NAME_XxYxZ_TYPE.raw), data file names against the header's directory, and the
// excerpts of file text quoted in messages (always one printable line).
#include <cmath>

#include "io/volume_formats.h"
#include "io/volume_header.h"
#include "tools/cli_byte_size.h"
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)cli::byte_size(text);
  (void)parse_voxel_type(text);
  (void)parse_table(text);
  (void)io::parse_int(text);
  (void)io::parse_double(text);
  (void)io::parse_doubles(text);
  (void)io::split_words(text);
  const std::string e = io::excerpt(text);
  if (e.size() > 60) std::abort();
  for (const char c : e)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) std::abort();
  if (text.find('\0') == std::string::npos)  // file names hold no NUL
    fuzz::expect_only_errors([&] { (void)io::describe_raw_volume(text, {}, io::Compression::None); }, text);
  fuzz::expect_only_errors([&] {
    const std::string p = io::data_file_path("/data/head.nhdr", text, false, "data file");
    // Only relative names are accepted, and they resolve inside /data.
    if (!text.empty() && text[0] == '/') std::abort();
    if (p.rfind("/data/", 0) != 0) std::abort();
  });
  return 0;
}
