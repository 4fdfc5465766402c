// Where the vertex of an active grid edge goes. Every policy is a pure function of the
// edge and a fixed stencil of samples around it, so all cells sharing the edge agree
// bit for bit and the mesh stays welded.
#pragma once

#include <algorithm>

namespace eg {

// Cut parameters stay this far from the edge ends so that no vertex lands on a grid
// point: a sample equal to the isovalue then creates neither a hole nor two vertices
// at one position. 2^-10 of a cell is exact in float for coordinates below 8192 cells.
inline constexpr double kCutMargin = 1.0 / 1024.0;

// Linear interpolation along the edge from f0 (at t = 0) to f1 (at t = 1). The caller
// guarantees that exactly one of f0, f1 is below iso, so f0 != f1.
inline double linear_cut(double f0, double f1, double iso) noexcept {
  const double t = (iso - f0) / (f1 - f0);
  return std::clamp(t, kCutMargin, 1.0 - kCutMargin);
}

}  // namespace eg
