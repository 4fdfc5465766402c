// The apron of a format-4 tile (io/vdb_volume.h) stored beside its tree: the samples of
// the tile's held box that are not its own, in a compact string, for the writer
// (io/vdb_writer.cpp) and the tiled source (io/vdb_tiled_source.cpp).
//
// Why beside the tree: an apron of b samples below and a above in the tree itself costs
// a whole layer of 8^3 leaves per + side (9^3 leaves per 64^3 tile instead of 8^3, each
// with its masks, headers and compressed chunk): 1.35x the file without aprons on a
// 1024^3 volume. The same samples as one compressed run per tile cost 1.06x.
//
// Layout of the samples: the rows (x runs) of the held box in z, then y order; a row
// outside the own box's y or z range is whole, a row inside it holds only its samples
// below and above the own box in x. Values are the volume's voxel type, bytes as in
// memory. The string is a one-byte codec tag, then the payload:
//   'n' the bytes as they are; 'z' a zlib stream; 'b' a Blosc (LZ4, byte shuffle by the
//   voxel size) buffer.
// Nothing here includes OpenVDB.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "io/vdb_validate.h"  // IndexBox
#include "io/vdb_volume.h"    // VdbCompression

namespace eg::io::vdb {

// Calls row(z, y, x0, count) for each run of apron samples of `held` outside `own`
// (inclusive boxes, own inside held), in storage order. The one home of the layout.
template <class F>
void for_each_apron_run(const IndexBox& held, const IndexBox& own, F&& row) {
  for (std::int64_t z = held.lo[2]; z <= held.hi[2]; ++z)
    for (std::int64_t y = held.lo[1]; y <= held.hi[1]; ++y) {
      const bool inner = z >= own.lo[2] && z <= own.hi[2] && y >= own.lo[1] && y <= own.hi[1];
      if (!inner) {
        row(z, y, held.lo[0], held.hi[0] - held.lo[0] + 1);
        continue;
      }
      if (own.lo[0] > held.lo[0]) row(z, y, held.lo[0], own.lo[0] - held.lo[0]);
      if (held.hi[0] > own.hi[0]) row(z, y, own.hi[0] + 1, held.hi[0] - own.hi[0]);
    }
}

// Samples in the apron of `held` around `own`.
std::int64_t apron_samples(const IndexBox& held, const IndexBox& own);

// The apron's bytes (apron_samples * voxel_size of them) compressed as `c` asks.
std::string encode_apron(std::string_view bytes, VdbCompression c, std::size_t voxel_size);

// The apron's bytes decoded from `stored` into out (exactly `bytes` of them), or the
// problem with `stored` (an unknown tag, a payload that does not decode to exactly that
// many bytes) for the caller's one-line error.
std::optional<std::string> decode_apron(std::string_view stored, unsigned char* out, std::size_t bytes);

}  // namespace eg::io::vdb
