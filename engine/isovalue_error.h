// The isovalue error of a mesh against the volume it came from (the paper's Table 3).
//
// Every triangle is sampled on the barycentric lattice (i/k, j/k, 1 - i/k - j/k),
// 0 <= i + j <= k, vertices included: (k+1)(k+2)/2 points, 15 for k = 4. Each sample's
// world position p is mapped back to index space, D^-1 (p - origin) / spacing, and the
// trilinear interpolant f of the volume is evaluated there. The result is the min and the
// max of f - iso over all samples, in the volume's value units.
//
// - A plain Marching Cubes vertex lies on the interpolant's isosurface along its grid
//   edge, so its error is 0 up to float rounding of the stored position; all the error
//   comes from triangle interiors (chords of a curved surface) and from moved vertices.
// - The measure is affine-invariant: scaling the mesh and the volume's spacing together,
//   or shifting the mesh and the origin together, gives the same numbers.
// - Samples are clamped to the volume's box [0, dims - 1]. Positions further than a
//   rounding tolerance outside the box (1e-3 voxel) mean the mesh does not belong to this
//   volume (wrong spacing or origin): that throws Error(InvalidArgument).
// - Samples whose interpolant is not finite (a NaN or infinite voxel among the eight
//   corners of their cell) are skipped; `samples` counts the ones that were used.
#pragma once

#include <cstddef>

#include "edgegroups/edgegroups.h"

namespace eg {

struct IsovalueError {
  double min = 0, max = 0;       // of (value - iso); both 0 when no sample was used
  int samples_per_triangle = 15;  // (k+1)(k+2)/2
  std::size_t samples = 0;        // finite samples over all triangles
};

// Parallel (tbb::parallel_reduce) and deterministic: min and max do not depend on the
// order of the reduction. k must be in [1, 64]. Throws Error(InvalidArgument) on a bad k,
// an invalid volume, malformed mesh buffers or a mesh outside the volume's box.
IsovalueError isovalue_error(const Mesh& mesh, const VolumeView& volume, double iso, int k = 4);

}  // namespace eg
