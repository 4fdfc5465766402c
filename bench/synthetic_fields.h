// Synthetic float32 scalar fields for the throughput benchmarks (bench/README.md).
//
// Both benchmark binaries (eg_throughput, vtk_throughput) link the same compiled copy of
// these generators (library eg_bench_common), so their inputs are bit-identical.
// Volumes are x-fastest (edgegroups.h convention); samples sit at integer grid
// coordinates (x, y, z) = (i, j, k), spacing 1, origin 0. Both fields are meant for
// isovalue 0.
#pragma once

#include <edgegroups/edgegroups.h>

#include <optional>
#include <string_view>

namespace egbench {

enum class Field {
  Sphere,  // signed distance to a sphere: |p - c| - R, c = volume centre,
           // R = 0.4 * (smallest dim - 1). Sparse: one closed surface.
  Gyroid,  // sin(wx)cos(wy) + sin(wy)cos(wz) + sin(wz)cos(wx), w = 2 pi / kGyroidPeriod.
           // Dense: surface everywhere, triangles grow with the voxel count.
};

// Gyroid period in voxels (8 periods across 256 samples, 16 across 512).
inline constexpr double kGyroidPeriod = 32.0;

std::optional<Field> parse_field(std::string_view name) noexcept;
const char* field_name(Field field) noexcept;  // "sphere", "gyroid"

// Fills out[(k * Y + j) * X + i] for the whole volume (dims must be positive).
void fill_field(Field field, const eg::Dims& dims, float* out);

// Allocates (without zero-fill) and fills a volume.
eg::Buffer<float> make_field(Field field, const eg::Dims& dims);

}  // namespace egbench
