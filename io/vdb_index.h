// The grid index of a converted .vdb (io/vdb_volume.h): where each tile grid lies in the
// file, in one file-level metadata entry at the start of the file, so that opening a
// file reads the index instead of walking the grid descriptors (one before each grid,
// each a random read of the disk: 32768 of them, 27 s on a 200 MB/s disk with a cold
// page cache, for a 2048^3 volume whose active tiles take 5 s to read).
//
// The one home of the index's key and layout, for the writer (io/vdb_writer.cpp) and the
// layout check (io/vdb_validate.cpp), which takes the grids from it.
//
// Layout: the file metadata's string entry kIndexKey, ASCII (pyopenvdb hands file
// metadata strings to Python as text), fixed width, every number lower-case hex:
//   "EGINDEX1", the tile counts x, y, z and the grid count N (8 digits each), then per
//   grid in file order its grid, block and end positions (OpenVDB's GridDescriptor stream
//   offsets, 12 digits each): 40 + 36 N characters.
// The writer reserves the entry (all positions 0) before the first grid and fills it in
// after the last, in place: the same length, so the file's other bytes do not move.
//
// What the index does not hold, because the file says it once already: grid g's name is
// vdb::tile_grid_name of its tile (x fastest), its type and half-float flag those of the
// first grid, its instance parent empty, its descriptor starts where grid g - 1 ends (the
// first one right after the grid count); its box is its tile's (the tiled source checks
// its edgegroups_box_* metadata against it when reading it), the value ranges are the
// last grid's edgegroups_brick_ranges.
//
// The index is input like any other: at open, its length, tile and grid counts and every
// grid's positions are checked against the file (each grid's descriptor exactly where
// the previous grid ends, positions in order, inside the file); each grid's own
// descriptor is compared with what the index made of it when the grid is read
// (vdb::check_descriptor). A mismatch is Error(InvalidInput), one line.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "io/vdb_validate.h"

namespace eg::io::vdb {

inline constexpr const char* kIndexKey = "edgegroups_index";

struct GridIndex {
  struct Positions {
    std::int64_t grid_pos = 0, block_pos = 0, end_pos = 0;
  };
  std::array<std::int64_t, 3> tiles{1, 1, 1};
  std::vector<Positions> grids;  // tiles[0] * tiles[1] * tiles[2] of them
};

// Characters of the index of `grids` grids.
std::size_t index_chars(std::int64_t grids);

// The index as text; Error(Internal) for a position of more than 12 hex digits.
std::string encode_index(const GridIndex& index);

// The grids of a file whose metadata holds the index `text`, after its grid count
// `count` and its first grid's descriptor `first` (read at `first.header_pos`, as
// check_file reads every descriptor of a file without an index). Checks the index as the
// header comment says; throws Error(InvalidInput) "PATH: corrupt edgegroups index: ...".
std::vector<GridEntry> grids_from_index(const std::string& path, std::string_view text, std::int64_t count,
                                        const GridEntry& first, std::int64_t file_size);

}  // namespace eg::io::vdb
