#include "io/vdb_index.h"

#include <cstdio>

#include "edgegroups/edgegroups.h"
#include "io/vdb_grid.h"  // tile_grid_name
#include "io/volume_error.h"

namespace eg::io::vdb {

namespace {

constexpr std::string_view kMagic = "EGINDEX1";
constexpr int kCountDigits = 8, kPositionDigits = 12;
constexpr std::size_t kHeaderChars = kMagic.size() + 4 * kCountDigits;
constexpr std::size_t kGridChars = 3 * kPositionDigits;

void put_hex(std::string& out, std::int64_t v, int digits) {
  if (v < 0 || (digits < 16 && v >> (4 * digits) != 0))
    throw Error(ErrorCode::Internal, "edgegroups index: " + std::to_string(v) + " does not fit in " +
                                         std::to_string(digits) + " hex digits");
  char text[17];
  std::snprintf(text, sizeof text, "%0*llx", digits, static_cast<unsigned long long>(v));
  out.append(text, std::size_t(digits));
}

// Reads fixed-width hex numbers from the index text.
class Reader {
 public:
  Reader(const std::string& path, std::string_view text) : path_(path), text_(text) {}
  std::int64_t hex(int digits) {
    std::int64_t v = 0;
    for (int i = 0; i < digits; ++i, ++at_) {
      const char c = text_[at_];
      const int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
      if (d < 0) corrupt("a character that is not a hex digit at offset " + std::to_string(at_));
      v = v * 16 + d;
    }
    return v;
  }
  [[noreturn]] void corrupt(const std::string& problem) const {
    fail(ErrorCode::InvalidInput, path_, "corrupt edgegroups index (" + std::string(kIndexKey) + "): " + problem);
  }

 private:
  const std::string& path_;
  std::string_view text_;
  std::size_t at_ = kMagic.size();
};

}  // namespace

std::size_t index_chars(std::int64_t grids) { return kHeaderChars + std::size_t(grids) * kGridChars; }

std::string encode_index(const GridIndex& index) {
  std::string out(kMagic);
  out.reserve(index_chars(std::int64_t(index.grids.size())));
  for (std::int64_t t : index.tiles) put_hex(out, t, kCountDigits);
  put_hex(out, std::int64_t(index.grids.size()), kCountDigits);
  for (const GridIndex::Positions& g : index.grids)
    for (std::int64_t pos : {g.grid_pos, g.block_pos, g.end_pos}) put_hex(out, pos, kPositionDigits);
  return out;
}

std::vector<GridEntry> grids_from_index(const std::string& path, std::string_view text, std::int64_t count,
                                        const GridEntry& first, std::int64_t file_size) {
  Reader r(path, text);
  // The length first: it bounds everything read after it (count is bounded by the file).
  if (text.size() != index_chars(count) || text.substr(0, kMagic.size()) != kMagic)
    r.corrupt(std::to_string(text.size()) + " characters, not " + std::string(kMagic) + " and the " +
              std::to_string(index_chars(count)) + " of the file's " + std::to_string(count) + " grids");
  std::array<std::int64_t, 3> tiles{};
  std::int64_t product = 1;
  bool overflow = false;
  for (std::int64_t& t : tiles) {
    t = r.hex(kCountDigits);
    if (t < 1) r.corrupt("a tile count of 0");
    overflow |= __builtin_mul_overflow(product, t, &product);
  }
  if (r.hex(kCountDigits) != count || overflow || product != count)
    r.corrupt("its tile and grid counts disagree with the file's " + std::to_string(count) + " grids");
  std::vector<GridEntry> grids;
  grids.reserve(std::size_t(count));
  std::int64_t header_pos = first.header_pos;
  for (std::int64_t g = 0; g < count; ++g) {
    GridEntry e;
    e.unique_name = tile_grid_name(count, g % tiles[0], g / tiles[0] % tiles[1], g / (tiles[0] * tiles[1]));
    e.type = first.type;
    e.half = first.half;
    e.header_pos = header_pos;
    e.grid_pos = r.hex(kPositionDigits);
    e.block_pos = r.hex(kPositionDigits);
    e.end_pos = r.hex(kPositionDigits);
    const std::string what = "grid " + std::to_string(g) + " ('" + e.unique_name + "')";
    if (e.grid_pos != header_pos + std::int64_t(descriptor_bytes(e).size()))
      r.corrupt(what + " does not start right after its descriptor at byte " + std::to_string(header_pos));
    if (e.block_pos < e.grid_pos || e.end_pos < e.block_pos || e.end_pos > file_size)
      r.corrupt(what + " has positions " + std::to_string(e.grid_pos) + ", " + std::to_string(e.block_pos) + ", " +
                std::to_string(e.end_pos) + " out of order or past the end of the file (" + std::to_string(file_size) +
                " bytes)");
    if (g == 0 && (e.unique_name != first.unique_name || !first.instance_parent.empty() || e.grid_pos != first.grid_pos ||
                   e.block_pos != first.block_pos || e.end_pos != first.end_pos))
      r.corrupt("the first grid's descriptor differs from its entry");
    header_pos = e.end_pos;
    grids.push_back(std::move(e));
  }
  return grids;
}

}  // namespace eg::io::vdb
