// What a Draco (.drc) file declares before Draco decodes it. Draco 1.5.5's decoders size
// their buffers by the counts in a file's header before reading the data they count (a
// 60-byte mesh found by fuzzing made it fill 16 GB over 145 s): read_drc checks those
// counts against the file's size first.
//
// Read: the header, the metadata (by Draco's own MetadataDecoder) and the connectivity
// counts of the two mesh encodings of bitstream 2.2, the only one Draco has written since
// 1.3 (2018): sequential (faces, points) and Edgebreaker (encoded vertices, faces, split
// symbols). Older bitstreams and point clouds are refused.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace eg::io {

// At most this many faces per byte of file: 0.03 bits a face. Real meshes take bits
// (Edgebreaker's connectivity alone is about 1.5 bits a face, positions more), so this
// only stops counts that no data could back.
inline constexpr std::uint64_t kDracoFacesPerByte = 256;

struct DracoCounts {
  bool edgebreaker = false;
  std::uint64_t faces = 0;
  std::uint64_t vertices = 0;  // Edgebreaker: encoded vertices plus split symbols; sequential: points
};

// The counts of a Draco mesh file's header. Throws Error(InvalidInput) "PATH: ..." for a
// file that is not a Draco triangle mesh of bitstream 2.2, and for counts beyond the
// file: more than kDracoFacesPerByte faces per byte, or more vertices than 3 per face
// (plus, for sequential points that no face uses, kDracoFacesPerByte per byte).
DracoCounts draco_mesh_counts(const std::string& path, std::string_view bytes);

}  // namespace eg::io
