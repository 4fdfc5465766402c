#include "engine/region_field.h"

#include <tbb/parallel_for.h>

#include "engine/grid_keys.h"

namespace eg {

RegionField::RegionField(const SampleField& field, const Dims& lo, const Dims& hi) : field_(field), lo_(lo) {
  const Vec3 s = field.spacing(), o = field.origin();
  for (int a = 0; a < 3; ++a) {
    if (lo[a] % 2 != 0) throw Error(ErrorCode::Internal, "a repair region must start at even indices");
    dims_[a] = hi[a] - lo[a] + 1;
    origin_[a] = o[a] + double(lo[a]) * s[a];
  }
}

void RegionField::to_region(Buffer<std::uint64_t>& vertex_edges, Buffer<std::uint64_t>& triangle_cells,
                            const Dims& grid) const {
  tbb::parallel_for(std::size_t(0), vertex_edges.size(), [&](std::size_t i) {
    GridEdge e = decode_edge(vertex_edges[i], grid);
    vertex_edges[i] = edge_key(dims_, e.p[0] - lo_[0], e.p[1] - lo_[1], e.p[2] - lo_[2], e.axis);
  });
  tbb::parallel_for(std::size_t(0), triangle_cells.size(), [&](std::size_t i) {
    std::int64_t q[3];
    decode_cell(triangle_cells[i], grid, q);
    for (int a = 0; a < 3; ++a) q[a] -= lo_[a];
    triangle_cells[i] = cell_id(dims_, q);
  });
}

}  // namespace eg
