// The smallest pipeline: wrap caller memory, extract, measure. Built against the
// installed package by tests/test_install.cpp.
#include <edgegroups/edgegroups.h>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  const std::int64_t X = 48, Y = 48, Z = 48;
  std::vector<float> field(X * Y * Z);
  for (std::int64_t z = 0; z < Z; ++z)
    for (std::int64_t y = 0; y < Y; ++y)
      for (std::int64_t x = 0; x < X; ++x)
        field[(z * Y + y) * X + x] = float(std::hypot(x - 23.5, y - 23.5, z - 23.5));  // distance to the centre

  try {
    eg::VolumeView v{field.data(), {X, Y, Z}, eg::VoxelType::Float32, {0.5, 0.5, 0.5}, {0, 0, 0}};
    eg::Mesh m = eg::extract(v, eg::ExtractOptions{/*isovalue*/ 16.0});
    eg::QualityReport r = eg::measure_quality(m);
    std::printf("%zu vertices, %zu triangles, min radius ratio %.3f, boundary edges %zu\n", m.vertex_count(),
                m.triangle_count(), r.min, r.boundary_edges);
    return r.boundary_edges == 0 && m.triangle_count() > 0 ? 0 : 1;
  } catch (const eg::Error& e) {
    std::fprintf(stderr, "edgegroups: %s\n", e.what());
    return 2;
  }
}
