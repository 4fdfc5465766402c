// Where the Marching Cubes kernel put a cell's vertices and triangles, found again from
// its row bookkeeping (engine/box_rows.h) rather than from a key stored per vertex and
// per triangle: the rank of an edge among its row's active edges is a popcount of the
// state bits, and a cell's first triangle a prefix sum over its cell row, computed once
// per row that is asked about. What the repair pass needs in core.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/box_rows.h"
#include "engine/case_table.h"

namespace eg {

inline constexpr std::uint32_t kNoVertex = 0xffffffffu;

// A cell of the mesh: its case, its triangles (consecutive slots) and the vertex on each
// of its 12 cube edges (engine/cube.h numbering).
struct CellLayout {
  int case_index = 0;  // Bourke's rule; 0 for a cell with a NaN corner (it has no triangles)
  int triangle_count = 0;
  std::uint64_t first_triangle = 0;
  std::array<std::uint32_t, 12> vertex{};  // kNoVertex where the edge is not active
};

class CellLocator {
 public:
  // The kernel's bookkeeping of a box whose sample (0, 0, 0) is at global box_lo, and
  // the table it used.
  CellLocator(std::shared_ptr<const BoxRows> rows, const CaseTable& table, const Dims& box_lo)
      : rows_(std::move(rows)), table_(table), box_lo_(box_lo) {}

  // The layout of the cell whose corner 0 is at global sample q; false when that cell is
  // not one of the box's. Thread-safe.
  bool locate(const std::int64_t q[3], CellLayout& out) const;

 private:
  // Per cell row: the cell's first triangle relative to the row's, by x.
  const std::vector<std::uint32_t>& triangle_prefix(std::int64_t row) const;

  std::shared_ptr<const BoxRows> rows_;
  const CaseTable& table_;
  Dims box_lo_;
  mutable std::mutex mutex_;
  mutable std::unordered_map<std::int64_t, std::unique_ptr<std::vector<std::uint32_t>>> prefix_;
};

}  // namespace eg
