// Synthetic scalar fields for the throughput benchmarks (bench/README.md).
//
// Every benchmark binary (eg_throughput, vtk_throughput, vdb_throughput) links the same
// compiled copy of these generators (library eg_bench_common), so their inputs are
// bit-identical. Volumes are x-fastest (edgegroups.h convention); samples sit at integer
// grid coordinates (x, y, z) = (i, j, k), spacing 1, origin 0.
#pragma once

#include <edgegroups/edgegroups.h>

#include <cstdint>
#include <optional>
#include <string_view>

namespace egbench {

enum class Field {
  Sphere,  // float32, signed distance to a sphere: |p - c| - R, c = volume centre,
           // R = 0.4 * (smallest dim - 1). Sparse: one closed surface. Isovalue 0.
  Gyroid,  // float32, sin(wx)cos(wy) + sin(wy)cos(wz) + sin(wz)cos(wx),
           // w = 2 pi / kGyroidPeriod. Dense: surface everywhere. Isovalue 0.
  Noisy,   // uint8, CT-like: kNoisyBlobs Gaussian blobs over a background, plus Gaussian
           // noise of sigma kNoisySigma grey levels, rounded and clamped (see
           // synthetic_fields.cpp). Isovalue kNoisyIsovalue, in the blobs' flank, where
           // the noise roughens the surface; the background and the blobs' cores stay
           // far from it.
};

// Gyroid period in voxels (8 periods across 256 samples, 16 across 512).
inline constexpr double kGyroidPeriod = 32.0;

// The noisy field: its blobs, noise and isovalue; one fixed seed, so every process
// generates the same volume.
inline constexpr int kNoisyBlobs = 48;
inline constexpr double kNoisySigma = 6.0;         // grey levels
inline constexpr double kNoisyBackground = 20.0;   // grey level outside the blobs
inline constexpr double kNoisyPlateau = 220.0;     // grey level where the blobs saturate
inline constexpr double kNoisyIsovalue = 100.5;    // 0.4 of the way up the flank
inline constexpr std::uint64_t kNoisySeed = 20261217;

std::optional<Field> parse_field(std::string_view name) noexcept;
const char* field_name(Field field) noexcept;  // "sphere", "gyroid", "noisy"
eg::VoxelType field_type(Field field) noexcept;
double field_isovalue(Field field) noexcept;   // the isovalue the field is meant for

// Generates the field on a grid of dims (all positive), spacing 1, origin 0.
eg::Volume make_field(Field field, const eg::Dims& dims);

}  // namespace egbench
