// The quality repair pass: after vertex placement, every vertex near a bad
// triangle moves to the best of a few candidate positions of its own grid edge.
//
// Candidates. Each vertex's candidates are the positions place_vertex
// (engine/vertex_placement.h) gives its edge under the cut policies of
// repair_candidate_policies, plus its current position: the plain cut point, the
// displaced one, Macet projections of several strengths, with and without the gain,
// projections along a second normal estimate (NormalEstimate::EdgeDerivative), and
// projections of other points of the edge than its midpoint (CutPolicy::target), which
// slide a vertex in its tangent plane where the midpoint projection cannot move it.
// Every candidate is a pure function of the edge and a fixed stencil of samples, so the
// mesh stays welded (one vertex per active grid edge; only positions change) and keeps
// the topology of the kernel's mesh.
//
// Sweep. The pass visits only the cells that hold a triangle with radius ratio below
// the threshold, and in them the vertices of their triangles. A vertex takes the
// candidate that maximises the worst radius ratio of the triangles its move can change
// — its incident triangles, or with the dynamic table every triangle of the polygons it
// is a corner of, triangulated by the kernel's rule (engine/dynamic_triangulation.h) —
// among the candidates that add no fold-over (a triangle whose normal points along
// +grad f of the cell's trilinear interpolant at its centroid; fewer is better first).
// Qualities are compared as sorted lists clamped at the threshold ("leximin": lifting
// one of two equally bad triangles counts). A vertex moves only when that is strictly
// better than staying (ties: the earlier candidate), so a mesh without bad triangles is
// returned unchanged, fold-overs never increase, and every move raises the sorted list
// of all clamped qualities: the pass ends. When a sweep moves no vertex, the vertices
// of each remaining bad triangle are tried in pairs (every pair of candidates; serial,
// in edge-key order), for the local optima where either vertex alone makes some
// triangle worse. Passes repeat on the cells still holding a bad triangle until
// nothing moves or `passes` is reached.
//
// Determinism. Vertices are visited by their global edge key and cells identified by
// their global index (never by vertex or triangle numbers), in 24 colour classes
// (edge axis x parity of its lower sample's coordinates): two vertices of one class
// share no cell, so each class runs in parallel with the result of a serial sweep (the
// pair step is serial: it sees only the few triangles single moves could not fix). The
// output is the same for any thread count and for any order of the input's vertices
// and triangles (as sets; a cell whose triangulation changes gets its triangles
// rewritten into its own slots in ascending slot order).
#pragma once

#include <cstdint>
#include <vector>

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/cut_policy.h"
#include "engine/sample_field.h"

namespace eg {

struct RepairParams {
  double threshold = 0.35;  // visit the cells of triangles with radius ratio below this
  int passes = 8;           // sweeps at most
};

// The per-edge cut policies whose positions are a vertex's candidates (besides its
// current position), in tie-breaking order: least moved first. `used` is the policy the
// mesh was made with; its gain (0.3 when it had none) and move limit are kept.
std::vector<CutPolicy> repair_candidate_policies(const CutPolicy& used);

// Repairs `mesh` in place. vertex_edges and triangle_cells are the kernel's optional
// outputs for this mesh (engine/marching_cubes.h), keyed in the grid of `field`;
// `table` and `isovalue` are those the mesh was extracted with (a fixed table keeps
// its triangles; the dynamic table re-chooses them). Updates normals and face groups
// when the mesh has them. Reads only samples of the visited cells and their edges'
// stencils. The parameters come from plan_extraction (engine/extract_options.h), which
// validated them. Runs in the caller's oneTBB arena. Throws Error(InvalidArgument) when
// the mesh does not match the field.
ExtractStats::Repair repair_mesh(Mesh& mesh, const Buffer<std::uint64_t>& vertex_edges,
                                 const Buffer<std::uint64_t>& triangle_cells, const CaseTable& table, double isovalue,
                                 const CutPolicy& used, const SampleField& field, const RepairParams& params);

}  // namespace eg
