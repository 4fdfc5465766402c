// Where the vertex of an active grid edge goes. Every rule here is a pure function of
// the edge and a fixed stencil of samples around it (its two ends and their
// central-difference neighbours), so all cells sharing the edge agree bit for bit and
// the mesh stays welded and crack-free.
#pragma once

#include <algorithm>
#include <cmath>

#include "edgegroups/edgegroups.h"

namespace eg {

// Cut parameters stay this far from the edge ends so that no vertex lands on a grid
// point: a sample equal to the isovalue then creates neither a hole nor two vertices
// at one position. 2^-10 of a cell is exact in float for coordinates below 8192 cells.
inline constexpr double kCutMargin = 1.0 / 1024.0;

inline double clamp_cut(double t) noexcept { return std::clamp(t, kCutMargin, 1.0 - kCutMargin); }

// Linear interpolation along the edge from f0 (at t = 0) to f1 (at t = 1). The caller
// guarantees that exactly one of f0, f1 is below iso, so f0 != f1.
inline double linear_cut(double f0, double f1, double iso) noexcept { return clamp_cut((iso - f0) / (f1 - f0)); }

// Perlin & Hoffert's gain (docs/paper_notes.md §6): bias(b, t) = t^(ln b / ln 0.5);
// gain(g, t) = bias(1 - g, 2t) / 2 below 1/2, 1 - bias(1 - g, 2 - 2t) / 2 above. For
// g < 1/2 it pulls t toward the middle of the edge, most near the ends; 0, 1/2 and 1
// are fixed and gain(1 - t) = 1 - gain(t), so the edge's direction does not matter.
inline double perlin_gain(double g, double t) noexcept {
  const double exponent = std::log(1.0 - g) / std::log(0.5);
  return t < 0.5 ? 0.5 * std::pow(2.0 * t, exponent) : 1.0 - 0.5 * std::pow(2.0 - 2.0 * t, exponent);
}

// How the isosurface normal at a cut point is estimated (engine/vertex_placement.h).
enum class NormalEstimate {
  // Central-difference gradients at the edge's two samples, interpolated to the cut point
  // (the kernel's, and the normals written with --normals).
  CentralDifferences,
  // The same, with the component along the edge replaced by the exact derivative of the
  // linear interpolant along it, (f1 - f0) / h: the gradient of the trilinear
  // interpolant at the cut point, averaged over the cells around the edge. A second,
  // independent estimate: one of the repair pass's candidates (engine/repair.h).
  EdgeDerivative,
};

// The cut-point rule of one extraction (the kernel's parameter; see ExtractOptions).
struct CutPolicy {
  double gain = 0.0;  // 0: none; else Perlin gain on t
  Macet macet = Macet::None;
  double max_move = 0.5;  // projection guard: the largest move, in cells (see project_midpoint)
  double strength = 1.0;  // fraction of the projection's move that is made (1: the paper's)
  NormalEstimate normal = NormalEstimate::CentralDifferences;  // the normal Macet projects along
  // The point of the edge that Macet projects, as an edge parameter: 0.5 is the paper's
  // midpoint. Other points give the repair pass (engine/repair.h) tangential moves where
  // the midpoint projection cannot move: an edge cut at its middle (common on integer
  // data at an isovalue of k + 0.5) has its midpoint on the tangent plane already.
  double target = 0.5;
  // Macet::Warp (engine/macet_warp.h): grid points nearer the surface than this many
  // cells of the smallest spacing move away from it (`strength` of their deficit).
  double warp_distance = 0.4;
};

// The stencil of a box of cells: what it reads beyond its own samples (one declaration
// for the kernels' boxes and the bricks of accel/).
//
// surface_halo: the samples past the box's high side whose values decide which of the
// box's cells have a surface. Cube and Kuhn cells read their own corners only (0); a
// BCC tetrahedron of a cell joins its centre to the next cell's, the mean of corners one
// sample past the box (1). A brick whose own samples are all on one side may then still
// have a surface, so its activity is decided on its box grown by this much.
inline int surface_halo(Cell cell) noexcept { return cell == Cell::Bcc ? 1 : 0; }

// placement_halo: the samples a box needs around its own so that its cells and its
// edges' vertices are the whole grid's: the surface halo, and the central-difference
// neighbours of each edge's ends, read by the normals and by every Macet (the warp's
// per-point move reads the same neighbours: its gradient and the cuts of the point's
// other edges).
inline int placement_halo(const CutPolicy& cut, bool normals, Cell cell = Cell::Cube) noexcept {
  return std::max(surface_halo(cell), normals || cut.macet != Macet::None ? 1 : 0);
}

// Macet as a projection (the paper's Section 4.2): the edge midpoint m projected onto
// the tangent plane at the cut point c with unit normal n. Guard: a move longer than
// max_move (world units) is shortened to max_move along the same direction rather than
// dropped, because a plain vertex beside projected ones makes new slivers (docs/paper_notes.md §5b).
// Only `strength` of the move is made: half-way moves gave better worst triangles than
// full ones on the paper's CT data (bench/README.md). Returns true when the move was
// shortened.
inline bool project_midpoint(const double m[3], const double c[3], const double n[3], double max_move, double strength,
                             double out[3]) {
  double d = 0;
  for (int a = 0; a < 3; ++a) d += (m[a] - c[a]) * n[a];
  double move[3], len2 = 0;
  for (int a = 0; a < 3; ++a) {
    move[a] = (m[a] - d * n[a]) - c[a];
    len2 += move[a] * move[a];
  }
  const double len = std::sqrt(len2);
  const bool shortened = len > max_move;
  const double s = strength * (shortened ? max_move / len : 1.0);
  for (int a = 0; a < 3; ++a) out[a] = c[a] + s * move[a];
  return shortened;
}

}  // namespace eg
