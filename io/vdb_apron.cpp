// The apron string of a format-4 tile (io/vdb_apron.h).
#include "io/vdb_apron.h"

#include <blosc.h>
#include <zlib.h>

#include <climits>
#include <cstring>

#include "edgegroups/edgegroups.h"

namespace eg::io::vdb {

std::int64_t apron_samples(const IndexBox& held, const IndexBox& own) {
  std::int64_t n = 0;
  for_each_apron_run(held, own, [&](std::int64_t, std::int64_t, std::int64_t, std::int64_t count) { n += count; });
  return n;
}

std::string encode_apron(std::string_view bytes, VdbCompression c, std::size_t voxel_size) {
  if (bytes.size() > std::size_t(INT_MAX) - BLOSC_MAX_OVERHEAD)
    throw Error(ErrorCode::Internal, "an apron of " + std::to_string(bytes.size()) + " bytes");
  std::string out;
  switch (c) {
    case VdbCompression::None:
      out.reserve(1 + bytes.size());
      out += 'n';
      out += bytes;
      return out;
    case VdbCompression::Zip: {
      uLongf n = compressBound(uLong(bytes.size()));
      out.assign(1 + n, '\0');
      out[0] = 'z';
      // zlib's default level, as OpenVDB's zip chunks.
      if (compress2(reinterpret_cast<Bytef*>(out.data() + 1), &n, reinterpret_cast<const Bytef*>(bytes.data()),
                    uLong(bytes.size()), Z_DEFAULT_COMPRESSION) != Z_OK)
        throw Error(ErrorCode::Internal, "zlib failed to compress an apron");
      out.resize(1 + n);
      return out;
    }
    case VdbCompression::Blosc: {
      out.assign(1 + bytes.size() + BLOSC_MAX_OVERHEAD, '\0');
      out[0] = 'b';
      // LZ4 at level 9 with a byte shuffle, as OpenVDB's Blosc chunks; one thread (tiles
      // are compressed in parallel).
      const int n = blosc_compress_ctx(9, BLOSC_SHUFFLE, voxel_size, bytes.size(), bytes.data(), out.data() + 1,
                                       out.size() - 1, BLOSC_LZ4_COMPNAME, 0, 1);
      if (n <= 0) throw Error(ErrorCode::Internal, "Blosc failed to compress an apron");
      out.resize(1 + std::size_t(n));
      return out;
    }
  }
  throw Error(ErrorCode::Internal, "unknown apron compression");
}

std::optional<std::string> decode_apron(std::string_view stored, unsigned char* out, std::size_t bytes) {
  const std::string expected = " that does not decode to its " + std::to_string(bytes) + " bytes";
  if (stored.empty()) return "an empty apron";
  const std::string_view payload = stored.substr(1);
  switch (stored[0]) {
    case 'n':
      if (payload.size() != bytes) return "an uncompressed apron of " + std::to_string(payload.size()) + " bytes instead of " + std::to_string(bytes);
      std::memcpy(out, payload.data(), bytes);
      return std::nullopt;
    case 'z': {
      uLongf n = uLongf(bytes);
      uLong used = uLong(payload.size());
      if (uncompress2(out, &n, reinterpret_cast<const Bytef*>(payload.data()), &used) != Z_OK || n != bytes ||
          used != payload.size())
        return "a zlib apron" + expected;
      return std::nullopt;
    }
    case 'b': {
      // Blosc trusts its header: its sizes must be this payload's and the apron's.
      if (payload.size() < BLOSC_MIN_HEADER_LENGTH) return "a Blosc apron shorter than its header";
      std::size_t nbytes = 0, cbytes = 0, blocksize = 0;
      blosc_cbuffer_sizes(payload.data(), &nbytes, &cbytes, &blocksize);
      if (nbytes != bytes || cbytes != payload.size() || (nbytes > 0 && (blocksize == 0 || blocksize > nbytes)))
        return "a Blosc apron whose header does not match its " + std::to_string(payload.size()) + " bytes holding " +
               std::to_string(bytes);
      if (blosc_decompress_ctx(payload.data(), out, bytes, 1) != int(bytes)) return "a Blosc apron" + expected;
      return std::nullopt;
    }
    default: return "an apron of unknown encoding";
  }
}

}  // namespace eg::io::vdb
