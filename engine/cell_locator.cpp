#include "engine/cell_locator.h"

namespace eg {

const std::vector<std::uint32_t>& CellLocator::triangle_prefix(std::int64_t row) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = prefix_.find(row);
    if (it != prefix_.end()) return *it->second;
  }
  const BoxRows& b = *rows_;
  auto prefix = std::make_unique<std::vector<std::uint32_t>>(std::size_t(b.X), 0u);
  const Neighbourhood n = b.neighbourhood(row);
  if (n.first <= n.last && n.has_y && n.has_z) {
    const std::size_t stride = std::size_t((b.X + 63) & ~std::int64_t(63));
    std::vector<std::uint8_t> states(4 * stride), cases(std::size_t(b.X));
    std::uint8_t* const s[4] = {states.data(), states.data() + stride, states.data() + 2 * stride,
                                states.data() + 3 * stride};
    b.load_states(n, s);
    b.cell_cases(n, s, cases.data());
    std::uint32_t sum = 0;
    for (std::int64_t x = 0; x < b.X; ++x) {
      (*prefix)[std::size_t(x)] = sum;
      if (x >= n.first && x < n.last) sum += table_.triangle_count[cases[std::size_t(x)]];
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  return *prefix_.emplace(row, std::move(prefix)).first->second;  // a racing thread's equal copy wins
}

bool CellLocator::locate(const std::int64_t q[3], CellLayout& out) const {
  const BoxRows& b = *rows_;
  const std::int64_t x = q[0] - box_lo_[0], y = q[1] - box_lo_[1], z = q[2] - box_lo_[2];
  if (x < 0 || y < 0 || z < 0 || x + 1 >= b.X || y + 1 >= b.Y || z + 1 >= b.Z) return false;
  const std::int64_t r0 = y + b.Y * z, r1 = r0 + 1, r2 = r0 + b.Y, r3 = r2 + 1;  // rows (y|y+1, z|z+1)
  out.vertex.fill(kNoVertex);
  // The cube's edges as the kernel numbers their vertices (engine/marching_cubes.cpp, pass 5).
  auto x_edge = [&](int e, std::int64_t row) {
    if (b.bits.active_at(row, x, row, x + 1)) out.vertex[std::size_t(e)] = std::uint32_t(b.x_base(row) + b.bits.count_x(row, 0, x));
  };
  auto y_edge = [&](int e, std::int64_t row, std::int64_t at) {
    if (b.bits.active_at(row, at, row + 1, at))
      out.vertex[std::size_t(e)] = std::uint32_t(b.y_base(row) + b.bits.count_between(row, row + 1, 0, at));
  };
  auto z_edge = [&](int e, std::int64_t row, std::int64_t at) {
    if (b.bits.active_at(row, at, row + b.Y, at))
      out.vertex[std::size_t(e)] = std::uint32_t(b.z_base(row) + b.bits.count_between(row, row + b.Y, 0, at));
  };
  x_edge(0, r0), x_edge(2, r1), x_edge(4, r2), x_edge(6, r3);
  y_edge(3, r0, x), y_edge(1, r0, x + 1), y_edge(7, r2, x), y_edge(5, r2, x + 1);
  z_edge(8, r0, x), z_edge(9, r0, x + 1), z_edge(11, r1, x), z_edge(10, r1, x + 1);
  const std::vector<std::uint32_t>& prefix = triangle_prefix(r0);
  out.first_triangle = b.triangle_base[std::size_t(r0)] + prefix[std::size_t(x)];
  const std::uint32_t next = x + 1 < b.X ? prefix[std::size_t(x + 1)] : prefix[std::size_t(x)];
  out.triangle_count = int(next - prefix[std::size_t(x)]);
  // The case from the state bits (cells with a NaN corner have none: count 0).
  out.case_index = 0;
  if (out.triangle_count > 0) {
    const std::uint8_t s0 = std::uint8_t(b.bits.below(r0, x)), s1 = std::uint8_t(b.bits.below(r0, x + 1)),
                       s2 = std::uint8_t(b.bits.below(r1, x + 1)), s3 = std::uint8_t(b.bits.below(r1, x)),
                       s4 = std::uint8_t(b.bits.below(r2, x)), s5 = std::uint8_t(b.bits.below(r2, x + 1)),
                       s6 = std::uint8_t(b.bits.below(r3, x + 1)), s7 = std::uint8_t(b.bits.below(r3, x));
    out.case_index = s0 | s1 << 1 | s2 << 2 | s3 << 3 | s4 << 4 | s5 << 5 | s6 << 6 | s7 << 7;
  }
  return true;
}

}  // namespace eg
