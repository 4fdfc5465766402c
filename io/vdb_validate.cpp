#include "io/vdb_validate.h"

#include <blosc.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cctype>
#include <cstring>
#include <set>

#include "engine/bit_count.h"
#include "io/text_excerpt.h"
#include "io/vdb_index.h"
#include "io/volume_error.h"

namespace eg::io::vdb {

namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "OpenVDB files are read in host order: little-endian only");

constexpr std::int64_t kMagic = 0x56444220;  // "VDB " (openvdb::OPENVDB_MAGIC)
constexpr std::uint32_t kOldestVersion = 222;  // OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION
constexpr std::uint32_t kNewestVersion = 224;  // OPENVDB_FILE_VERSION of OpenVDB 10
constexpr std::uint32_t kCompressZip = 1, kCompressActiveMask = 2, kCompressBlosc = 4;
constexpr std::int64_t kBloscHeader = 16;  // BLOSC_MIN_HEADER_LENGTH

// Bytes of [begin, end) read front to back, from memory or through a ByteReader with a
// buffer. Every read is checked against end; a failure names the file, the part being
// read and the offset.
class Cursor {
 public:
  Cursor(const std::string& path, std::string context, std::int64_t begin, std::int64_t end, std::string_view bytes)
      : path_(path), context_(std::move(context)), pos_(begin), end_(std::min(end, begin + std::int64_t(bytes.size()))),
        declared_end_(end), data_(bytes.data()), data_begin_(begin), data_end_(begin + std::int64_t(bytes.size())) {}
  // Reads through `reader`, buffer_bytes at a time.
  Cursor(const std::string& path, std::string context, std::int64_t begin, std::int64_t end, const ByteReader& reader,
         std::int64_t buffer_bytes = kBufferBytes)
      : path_(path), context_(std::move(context)), pos_(begin), end_(std::min(end, reader.size())),
        declared_end_(end), reader_(&reader), buffer_(std::size_t(buffer_bytes)) {
    data_ = buffer_.data();
    data_begin_ = data_end_ = begin;
  }

  std::int64_t pos() const { return pos_; }
  std::int64_t left() const { return end_ - pos_; }
  void set_context(std::string context) { context_ = std::move(context); }

  template <class T>
  T get() {
    T v;
    copy(reinterpret_cast<char*>(&v), sizeof v);
    return v;
  }
  void copy(char* dst, std::size_t n) {
    need(std::int64_t(n));
    while (n > 0) {
      // What is left of a field longer than the buffer (the edgegroups index) in one
      // read, not a buffer at a time.
      if (reader_ && n > buffer_.size() && !(pos_ >= data_begin_ && pos_ < data_end_)) {
        if (reader_->read(pos_, dst, n) != n) corrupt("the file ends inside it (it shrank while being read?)");
        pos_ += std::int64_t(n);
        return;
      }
      available();
      const std::size_t k = std::min<std::size_t>(n, std::size_t(data_end_ - pos_));
      std::memcpy(dst, data_ + (pos_ - data_begin_), k);
      dst += k;
      pos_ += std::int64_t(k);
      n -= k;
    }
  }
  void skip(std::int64_t n) {
    if (n < 0) corrupt("negative length " + std::to_string(n));
    need(n);
    pos_ += n;
  }
  void seek(std::int64_t at) {
    if (at < 0 || (!reader_ && at < data_begin_)) corrupt("a position before its data");
    if (at > end_) truncated(at - pos_);
    pos_ = at;
  }
  // A uint32 length and that many bytes.
  std::string string(const char* what) {
    const auto n = get<std::uint32_t>();
    if (std::int64_t(n) > left())
      corrupt(std::string(what) + " of " + std::to_string(n) + " bytes, past the end of its data");
    std::string s(n, '\0');
    copy(s.data(), n);
    return s;
  }

  [[noreturn]] void corrupt(const std::string& problem) const {
    fail(ErrorCode::InvalidInput, path_,
         "corrupt OpenVDB file: " + context_ + problem + " (at byte " + std::to_string(pos_) + ")");
  }
  [[noreturn]] void truncated(std::int64_t n) const {
    corrupt(end_ < declared_end_ ? "the file ends inside it (truncated?)"
                                 : "a field of " + std::to_string(n) + " bytes runs past the end of its data");
  }

 private:
  static constexpr std::int64_t kBufferBytes = std::int64_t(1) << 20;

  void need(std::int64_t n) {
    if (n > left()) truncated(n);
  }
  // Makes the byte at pos_ available in data_.
  void available() {
    if (pos_ >= data_begin_ && pos_ < data_end_) return;
    if (!reader_) corrupt("internal: read outside the bytes given");
    const std::size_t want = std::size_t(std::min(std::int64_t(buffer_.size()), end_ - pos_));
    const std::size_t got = reader_->read(pos_, buffer_.data(), want);
    if (got == 0) corrupt("the file ends inside it (it shrank while being read?)");
    data_begin_ = pos_;
    data_end_ = pos_ + std::int64_t(got);
  }

  const std::string& path_;
  std::string context_;
  std::int64_t pos_, end_, declared_end_;
  const ByteReader* reader_ = nullptr;
  std::vector<char> buffer_;
  const char* data_ = nullptr;
  std::int64_t data_begin_ = 0, data_end_ = 0;
};

// ---- metadata ------------------------------------------------------------------------
// OpenVDB 10's registered metadata types of fixed size (openvdb::MetaTypes and the point
// index types): TypedMetadata<T>::readValue reads sizeof(T) whatever size the file
// says, so any other size would misalign every later field. "string" takes its size;
// every other type (unknown ones, and "__delayedload", which io/vdb_grid.h unregisters)
// is read as that many opaque bytes.
std::optional<std::int64_t> fixed_metadata_size(const std::string& type) {
  static const std::pair<const char*, std::int64_t> kSizes[] = {
      {"bool", 1},      {"float", 4},      {"double", 8},     {"int32", 4},        {"int64", 8},
      {"vec2i", 8},     {"vec2s", 8},      {"vec2d", 16},     {"vec3i", 12},       {"vec3s", 12},
      {"vec3d", 24},    {"vec4i", 16},     {"vec4s", 16},     {"vec4d", 32},       {"mat4s", 64},
      {"mat4d", 128},   {"ptidx32", 4},    {"ptidx64", 8},    {"ptdataidx32", 4},  {"ptdataidx64", 8}};
  for (const auto& [name, size] : kSizes)
    if (type == name) return size;
  return std::nullopt;
}

// The entries OpenVDB reads back: what check_metadata found of them.
struct MetadataSeen {
  std::optional<bool> half;  // "is_saved_as_half_float": how the grid's values are stored
  std::optional<std::string> index;  // the edgegroups index (io/vdb_index.h), a string
};

MetadataSeen check_metadata(Cursor& c) {
  MetadataSeen seen;
  const auto count = c.get<std::uint32_t>();
  if (std::int64_t(count) * 12 > c.left()) c.corrupt(std::to_string(count) + " metadata entries cannot fit in its data");
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string name = c.string("a metadata name");
    const std::string type = c.string("a metadata type name");
    const auto size = c.get<std::uint32_t>();
    const std::string what = "metadata '" + excerpt(name) + "' (" + excerpt(type) + ")";
    if (std::int64_t(size) > c.left()) c.corrupt(what + " of " + std::to_string(size) + " bytes runs past its data");
    if (const auto fixed = fixed_metadata_size(type); fixed && *fixed != std::int64_t(size))
      c.corrupt(what + " has " + std::to_string(size) + " bytes instead of " + std::to_string(*fixed));
    // GridBase::saveFloatAsHalf() is this entry (read as a boolean whatever its type),
    // not the grid descriptor: only a boolean is accepted, and it must agree with it.
    const bool half_entry = name == "is_saved_as_half_float";
    if (half_entry && type != "bool") c.corrupt(what + " is not a bool");
    if (type == "bool") {
      const auto b = c.get<std::uint8_t>();
      if (b > 1) c.corrupt(what + " is neither 0 nor 1");
      if (half_entry) seen.half = b == 1;
    } else if (name == kIndexKey && type == "string") {
      seen.index.emplace(size, '\0');
      c.copy(seen.index->data(), size);
    } else {
      c.skip(size);
    }
  }
  return seen;
}

// ---- transforms (math::Transform::read, the maps' read()) --------------------------------
void check_map(Cursor& c, bool nested) {
  const std::string type = c.string("a transform type name");
  static const std::pair<const char*, std::int64_t> kMaps[] = {
      {"AffineMap", 128},         {"UnitaryMap", 128},        {"ScaleMap", 120},
      {"UniformScaleMap", 120},   {"TranslationMap", 24},     {"ScaleTranslateMap", 144},
      {"UniformScaleTranslateMap", 144}};
  for (const auto& [name, size] : kMaps)
    if (type == name) return c.skip(size);
  if (type == "NonlinearFrustumMap" && !nested) {
    c.skip(48 + 8 + 8);  // bounding box, taper, depth
    return check_map(c, true);  // its linear part
  }
  c.corrupt("unknown transform map type '" + excerpt(type) + "'");
}

// ---- trees (tree::RootNode, InternalNode, LeafNode, io::readCompressedValues) -------------
struct ValueLayout {
  std::int64_t value_bytes = 4;  // the value type (root tiles, inactive values)
  std::int64_t data_bytes = 4;   // one value in a compressed chunk (2 for half floats)
  bool half = false;             // io::HalfReader: no chunk at all for 0 values
};

std::optional<ValueLayout> value_layout(const std::string& type, bool half) {
  if (type == "Tree_float_5_4_3") return ValueLayout{4, half ? 2 : 4, half};
  if (type == "Tree_double_5_4_3") return ValueLayout{8, half ? 2 : 8, half};
  if (type == "Tree_int32_5_4_3") return ValueLayout{4, 4, false};  // integers are never halved
  if (type == "Tree_int64_5_4_3") return ValueLayout{8, 8, false};
  return std::nullopt;
}

using Coord = std::array<std::int64_t, 3>;

// A node mask of `bits` bits (util::NodeMask: 64-bit words, bit i of word i / 64).
struct Mask {
  std::vector<std::uint64_t> words;
  bool on(std::size_t i) const { return (words[i >> 6] >> (i & 63)) & 1u; }
  std::int64_t count() const {
    std::int64_t n = 0;
    for (std::uint64_t w : words) n += bit_count(w);
    return n;
  }
};

class TreeCheck {
 public:
  TreeCheck(Cursor& c, ValueLayout layout, std::uint32_t compression, const std::optional<IndexBox>& within,
            bool decode_leaves)
      : c_(c), layout_(layout), compression_(compression), within_(within), decode_leaves_(decode_leaves) {}

  void topology() {
    const auto buffers = c_.get<std::int32_t>();
    if (buffers != 1) c_.corrupt("a tree with " + std::to_string(buffers) + " buffers (OpenVDB writes 1)");
    c_.skip(layout_.value_bytes);  // background
    const auto tiles = c_.get<std::uint32_t>(), children = c_.get<std::uint32_t>();
    const std::int64_t tile_bytes = 12 + layout_.value_bytes + 1, child_bytes = 12 + 2 * 4096 + 1;
    if (std::int64_t(tiles) * tile_bytes + std::int64_t(children) * child_bytes > c_.left())
      c_.corrupt(std::to_string(tiles) + " root tiles and " + std::to_string(children) +
                 " root children cannot fit in the grid's data");
    std::set<Coord> origins;
    for (std::uint32_t i = 0; i < tiles; ++i) {
      const Coord o = root_origin();
      c_.skip(layout_.value_bytes);
      if (c_.get<std::uint8_t>() > 1) c_.corrupt("a root tile's active flag is neither 0 nor 1");
      if (!origins.insert(o).second) c_.corrupt("two root tiles at " + text(o));
      check_inside(o, 4096, "a root tile");
    }
    std::optional<Coord> previous;
    for (std::uint32_t i = 0; i < children; ++i) {
      const Coord o = root_origin();
      // RootNode keeps its children in a map and reads their buffers in its order.
      if (previous && !(*previous < o)) c_.corrupt("root children out of order at " + text(o));
      if (origins.count(o)) c_.corrupt("a root child at " + text(o) + " where there is a tile");
      previous = o;
      check_inside(o, 4096, "a root child");
      internal_node(5, o);
    }
  }

  void buffers() {
    for (std::size_t i = 0; i < leaf_active_.size(); ++i) {
      Mask mask = read_mask(512);
      if (mask.count() != leaf_active_[i]) c_.corrupt("leaf " + std::to_string(i) + "'s buffer mask differs from its topology");
      values(512, leaf_active_[i], 64, decode_leaves_);
    }
  }

  std::size_t leaves() const { return leaf_active_.size(); }

 private:
  Coord root_origin() {
    Coord o{};
    for (auto& v : o) v = c_.get<std::int32_t>();
    for (auto v : o)
      if (v % 4096 != 0) c_.corrupt("a root node origin " + text(o) + " not on the 4096 grid");
    return o;
  }

  Mask read_mask(std::size_t bits) {
    Mask m;
    m.words.resize(bits / 64);
    c_.copy(reinterpret_cast<char*>(m.words.data()), bits / 8);
    return m;
  }

  // InternalNode<_, log2> at origin: child and value masks, values, then children.
  void internal_node(int log2, const Coord& origin) {
    const std::size_t slots = std::size_t(1) << (3 * log2);
    const int child_total = log2 == 5 ? 7 : 3;  // log2 of a child's extent
    const Mask children = read_mask(slots), active = read_mask(slots);
    for (std::size_t w = 0; w < children.words.size(); ++w)
      if (children.words[w] & active.words[w]) c_.corrupt("an internal node slot is both a child and an active tile");
    values(std::int64_t(slots), active.count(), std::int64_t(slots / 8), /*decode=*/true);
    // The slots that are a child or an active tile, in order (their set bits: most of a
    // tile grid's 32768 top slots are neither, and testing each was 2 % of a plain
    // extraction from .vdb).
    for (std::size_t w = 0; w < children.words.size(); ++w) {
      for (std::uint64_t bits = children.words[w] | active.words[w]; bits; bits &= bits - 1) {
        const std::size_t i = 64 * w + std::size_t(__builtin_ctzll(bits));
        const Coord o{origin[0] + (std::int64_t(i >> (2 * log2)) << child_total),
                      origin[1] + (std::int64_t((i >> log2) & ((1u << log2) - 1)) << child_total),
                      origin[2] + (std::int64_t(i & ((1u << log2) - 1)) << child_total)};
        if (!children.on(i)) {
          check_inside(o, std::int64_t(1) << child_total, "an active tile");
          continue;
        }
        check_inside(o, std::int64_t(1) << child_total, "a node");
        if (log2 == 5) {
          internal_node(4, o);
        } else {
          const Mask leaf = read_mask(512);
          leaf_active_.push_back(std::uint16_t(leaf.count()));
        }
      }
    }
  }

  // io::readCompressedValues of `slots` values, `active` of them active; a selection
  // mask has mask_bytes. `decode`: decompress the chunk too (see chunk()).
  void values(std::int64_t slots, std::int64_t active, std::int64_t mask_bytes, bool decode) {
    const bool mask_compressed = compression_ & kCompressActiveMask;
    const auto flag = c_.get<std::int8_t>();
    if (flag < 0 || flag > 6) c_.corrupt("unknown value compression flag " + std::to_string(flag));
    constexpr std::int8_t kAllValues = 6;  // NO_MASK_AND_ALL_VALS
    if (!mask_compressed && flag != kAllValues)
      c_.corrupt("value compression flag " + std::to_string(flag) + " in a grid without mask compression");
    if (flag == 2 || flag == 4 || flag == 5) c_.skip(layout_.value_bytes);  // one inactive value
    if (flag == 5) c_.skip(layout_.value_bytes);                           // and a second
    if (flag == 3 || flag == 4 || flag == 5) c_.skip(mask_bytes);          // the selection mask
    const std::int64_t count = mask_compressed && flag != kAllValues ? active : slots;
    if (layout_.half && count == 0) return;
    chunk(count * layout_.data_bytes, decode);
  }

  // io::readData of `bytes` bytes: a framed chunk when compressed, else the bytes. With
  // `decode` a compressed chunk is decompressed here, and must give exactly `bytes`.
  // Internal nodes' values always are: they are read in the middle of building the tree,
  // where OpenVDB leaks the nodes it has made when it throws. Leaves' are where OpenVDB
  // loads them later (delayed loading), since a throw there leaves the leaf's buffer
  // pointing at freed memory (LeafBuffer::doLoad); a leaf read with its grid may throw.
  void chunk(std::int64_t bytes, bool decode) {
    if (!(compression_ & (kCompressBlosc | kCompressZip))) return c_.skip(bytes);
    const auto n = c_.get<std::int64_t>();
    if (n <= 0) {
      // Stored uncompressed: OpenVDB reads -n bytes into the buffer before it compares.
      if (n < -c_.left() || -n != bytes)
        c_.corrupt("an uncompressed chunk of " + std::to_string(n < -c_.left() ? n : -n) + " bytes where " +
                   std::to_string(bytes) + " are expected");
      return c_.skip(-n);
    }
    if (n > c_.left()) c_.corrupt("a compressed chunk of " + std::to_string(n) + " bytes runs past the grid's data");
    if (compression_ & kCompressBlosc) {
      // Blosc trusts its own header: its sizes must be those of this chunk.
      if (n < kBloscHeader) c_.corrupt("a Blosc chunk of " + std::to_string(n) + " bytes (shorter than its header)");
      char header[kBloscHeader];
      c_.copy(header, sizeof header);
      std::int32_t nbytes, blocksize, cbytes;
      std::memcpy(&nbytes, header + 4, 4);
      std::memcpy(&blocksize, header + 8, 4);
      std::memcpy(&cbytes, header + 12, 4);
      if (nbytes != bytes || cbytes != n || (nbytes > 0 && (blocksize <= 0 || blocksize > nbytes)))
        c_.corrupt("a Blosc chunk whose header (" + std::to_string(nbytes) + " bytes from " + std::to_string(cbytes) +
                   ", blocks of " + std::to_string(blocksize) + ") does not match its " + std::to_string(n) +
                   " bytes holding " + std::to_string(bytes));
      if (!decode) return c_.skip(n - kBloscHeader);
      std::vector<char> packed(static_cast<std::size_t>(n)), unpacked(static_cast<std::size_t>(std::max<std::int64_t>(bytes, 1)));
      std::memcpy(packed.data(), header, sizeof header);
      c_.copy(packed.data() + kBloscHeader, std::size_t(n - kBloscHeader));
      if (blosc_decompress_ctx(packed.data(), unpacked.data(), std::size_t(bytes), 1) != bytes)
        c_.corrupt("a Blosc chunk that does not decompress to its " + std::to_string(bytes) + " bytes");
      return;
    }
    // zlib: uncompress() is bounded by both sizes
    if (!decode) return c_.skip(n);
    std::vector<char> packed(static_cast<std::size_t>(n)), unpacked(static_cast<std::size_t>(std::max<std::int64_t>(bytes, 1)));
    c_.copy(packed.data(), packed.size());
    uLongf got = uLongf(bytes);
    if (uncompress(reinterpret_cast<Bytef*>(unpacked.data()), &got, reinterpret_cast<const Bytef*>(packed.data()),
                   uLong(n)) != Z_OK ||
        std::int64_t(got) != bytes)
      c_.corrupt("a zlib chunk that does not decompress to its " + std::to_string(bytes) + " bytes");
  }

  void check_inside(const Coord& o, std::int64_t extent, const char* what) {
    if (!within_) return;
    for (int a = 0; a < 3; ++a)
      if (o[a] + extent - 1 < within_->lo[a] || o[a] > within_->hi[a])
        c_.corrupt(std::string(what) + " at " + text(o) + " outside the grid's box [" + text(within_->lo) + " " +
                   text(within_->hi) + "]");
  }

  static std::string text(const Coord& o) {
    return "(" + std::to_string(o[0]) + "," + std::to_string(o[1]) + "," + std::to_string(o[2]) + ")";
  }

  Cursor& c_;
  ValueLayout layout_;
  std::uint32_t compression_;
  std::optional<IndexBox> within_;
  bool decode_leaves_;
  std::vector<std::uint16_t> leaf_active_;  // active voxels of each leaf, in topology order
};

std::string grid_context(const GridEntry& grid) { return "grid '" + excerpt(grid_name(grid)) + "': "; }

// The grid's compression flags, metadata and transform; returns the flags.
std::uint32_t grid_header(Cursor& c, const GridEntry& grid) {
  const auto compression = c.get<std::uint32_t>();
  if (compression > (kCompressZip | kCompressActiveMask | kCompressBlosc))
    c.corrupt("unknown compression flags " + std::to_string(compression));
  const MetadataSeen seen = check_metadata(c);
  // OpenVDB reads the tree with the metadata's half flag but loads leaves later with the
  // descriptor's: the two must agree.
  if (seen.half.value_or(false) != grid.half)
    c.corrupt(std::string("its half-float flag (") + (seen.half.value_or(false) ? "on" : "off") +
              ") disagrees with its grid type (" + (grid.half ? "_HalfFloat" : "full floats") + ")");
  check_map(c, false);
  if (c.pos() > grid.block_pos) c.corrupt("its metadata and transform run past its block position");
  return compression;
}

void grid_tree(Cursor& c, const GridEntry& grid, std::uint32_t compression, const std::optional<IndexBox>& within,
               bool decode_leaves) {
  const std::optional<ValueLayout> layout = value_layout(grid.type, grid.half);
  if (!layout) c.corrupt("not a scalar grid (" + excerpt(grid.type) + ")");
  TreeCheck tree(c, *layout, compression, within, decode_leaves);
  tree.topology();
  if (c.pos() != grid.block_pos)
    c.corrupt("its topology ends at byte " + std::to_string(c.pos()) + ", not at its block position " +
              std::to_string(grid.block_pos));
  tree.buffers();
  if (c.pos() != grid.end_pos)
    c.corrupt("its voxel data ends at byte " + std::to_string(c.pos()) + ", not at its end position " +
              std::to_string(grid.end_pos));
}

void check_grid_in(const std::string& path, const GridEntry& grid, Cursor& c, const std::optional<IndexBox>& within,
                   bool decode_leaves) {
  if (!grid.instance_parent.empty())
    fail(ErrorCode::Unsupported, path,
         "grid '" + excerpt(grid_name(grid)) + "' is an instance of grid '" +
             excerpt(grid.instance_parent.substr(0, grid.instance_parent.find('\x1e'))) + "' (instanced grids are not supported)");
  const std::uint32_t compression = grid_header(c, grid);
  grid_tree(c, grid, compression, within, decode_leaves);
}

}  // namespace

std::size_t FileByteReader::read(std::int64_t at, char* dst, std::size_t n) const {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = ::pread(fd_, dst + done, n - done, off_t(at + std::int64_t(done)));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) fail(ErrorCode::IoError, path_, "cannot read: " + errno_text(errno));
    if (got == 0) break;
    done += std::size_t(got);
  }
  return done;
}

std::string grid_name(const GridEntry& grid) { return grid.unique_name.substr(0, grid.unique_name.find('\x1e')); }

bool is_scalar_grid_type(std::string_view type) { return value_layout(std::string(type), false).has_value(); }

constexpr std::int64_t kDescriptorReadBytes = 4096;

FileLayout check_file(const std::string& path, const ByteReader& reader) {
  const std::int64_t size = reader.size();
  // Small reads: the descriptors are spread over the file, one before each grid, and a
  // 1 MiB buffer read the whole file from the disk to find them.
  Cursor c(path, "header: ", 0, size, reader, kDescriptorReadBytes);
  if (size < 8 || c.get<std::int64_t>() != kMagic)
    fail(ErrorCode::InvalidInput, path, "not an OpenVDB file (bad magic number)");
  FileLayout layout;
  layout.version = c.get<std::uint32_t>();
  if (layout.version < kOldestVersion || layout.version > kNewestVersion)
    fail(ErrorCode::Unsupported, path,
         "OpenVDB file format version " + std::to_string(layout.version) + " (supported: " +
             std::to_string(kOldestVersion) + " to " + std::to_string(kNewestVersion) + "; re-save it with OpenVDB 10)");
  c.skip(8);  // library major and minor version
  if (c.get<char>() == 0)
    fail(ErrorCode::Unsupported, path, "the OpenVDB file was written as a stream, without grid offsets");
  char uuid[36];
  c.copy(uuid, sizeof uuid);
  for (int i = 0; i < 36; ++i) {
    const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash ? uuid[i] != '-' : !std::isxdigit(static_cast<unsigned char>(uuid[i])))
      c.corrupt("its UUID is not 36 characters of hex digits and dashes");
  }
  c.set_context("file metadata: ");
  const MetadataSeen file_metadata = check_metadata(c);
  c.set_context("grid descriptors: ");
  layout.descriptors_pos = c.pos();
  const auto count = c.get<std::int32_t>();
  if (count < 0 || std::int64_t(count) * 36 > c.left()) c.corrupt("a grid count of " + std::to_string(count));
  layout.indexed = file_metadata.index.has_value();
  if (layout.indexed && count < 1) c.corrupt("an edgegroups index in a file without grids");
  std::set<std::string> names;
  // With an index, the first descriptor only (read here as without one), the rest from it.
  for (std::int32_t g = 0; g < (layout.indexed ? 1 : count); ++g) {
    GridEntry e;
    e.header_pos = c.pos();
    e.unique_name = c.string("a grid name");
    e.type = c.string("a grid type name");
    constexpr std::string_view kHalf = "_HalfFloat";
    if (e.type.size() >= kHalf.size() && e.type.compare(e.type.size() - kHalf.size(), kHalf.size(), kHalf) == 0) {
      e.type.resize(e.type.size() - kHalf.size());
      e.half = true;
    }
    e.instance_parent = c.string("an instance parent name");
    e.grid_pos = c.get<std::int64_t>();
    e.block_pos = c.get<std::int64_t>();
    e.end_pos = c.get<std::int64_t>();
    c.set_context(grid_context(e));
    if (e.grid_pos != c.pos() || e.block_pos < e.grid_pos || e.end_pos < e.block_pos)
      c.corrupt("bad grid offsets " + std::to_string(e.grid_pos) + ", " + std::to_string(e.block_pos) + ", " +
                std::to_string(e.end_pos));
    if (e.end_pos > size)
      fail(ErrorCode::InvalidInput, path,
           "truncated OpenVDB file: grid '" + excerpt(grid_name(e)) + "' ends at byte " +
               std::to_string(e.end_pos) + ", past the end of the file (" + std::to_string(size) + " bytes)");
    if (!names.insert(e.unique_name).second) c.corrupt("a second grid of that name");
    c.seek(e.end_pos);
    c.set_context("grid descriptors: ");
    layout.grids.push_back(std::move(e));
  }
  if (layout.indexed) layout.grids = grids_from_index(path, *file_metadata.index, count, layout.grids[0], size);
  return layout;
}

std::string descriptor_bytes(const GridEntry& grid) {
  std::string out;
  const auto put_string = [&](const std::string& s) {
    const auto n = std::uint32_t(s.size());
    out.append(reinterpret_cast<const char*>(&n), sizeof n);
    out += s;
  };
  put_string(grid.unique_name);
  put_string(grid.half ? grid.type + "_HalfFloat" : grid.type);
  put_string(grid.instance_parent);
  for (std::int64_t pos : {grid.grid_pos, grid.block_pos, grid.end_pos})
    out.append(reinterpret_cast<const char*>(&pos), sizeof pos);
  return out;
}

void check_descriptor(const std::string& path, const GridEntry& grid, std::string_view bytes) {
  const std::string expected = descriptor_bytes(grid);
  if (std::int64_t(expected.size()) != grid.grid_pos - grid.header_pos || bytes.substr(0, expected.size()) != expected)
    fail(ErrorCode::InvalidInput, path,
         "corrupt OpenVDB file: grid '" + excerpt(grid_name(grid)) + "': its descriptor (at byte " +
             std::to_string(grid.header_pos) + ") differs from the file's edgegroups index");
}

void check_grid_header(const std::string& path, const GridEntry& grid, std::string_view bytes) {
  Cursor c(path, grid_context(grid), grid.grid_pos, grid.block_pos, bytes);
  grid_header(c, grid);
}

void check_grid(const std::string& path, const GridEntry& grid, std::string_view bytes,
                const std::optional<IndexBox>& within) {
  Cursor c(path, grid_context(grid), grid.grid_pos, grid.end_pos, bytes);
  check_grid_in(path, grid, c, within, /*decode_leaves=*/false);
}

void check_grid_for_delayed_loading(const std::string& path, const GridEntry& grid, const ByteReader& reader) {
  Cursor c(path, grid_context(grid), grid.grid_pos, grid.end_pos, reader);
  check_grid_in(path, grid, c, std::nullopt, /*decode_leaves=*/true);
}

}  // namespace eg::io::vdb
