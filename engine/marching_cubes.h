// Marching Cubes over a whole volume, in the edge-based passes of VTK's Flying Edges:
//   1. classify  — per x-row of samples: below/above/NaN state, active x-edges, and the
//                  trim range outside which the row is constant;
//   2. count     — per row: active y- and z-edges, and triangles per row of cells;
//   3. prefix-sum — vertex and triangle offsets per row (deterministic order);
//   4. vertices  — one vertex per active edge, placed by the cut policy;
//   5. triangles — per cell, from the case table, into the pre-allocated arrays.
// Vertex order: row by row (z, then y), and within a row its active x-edges, then
// y-edges, then z-edges, each by increasing x. Triangles: cell by cell in x-fastest
// order. Both are independent of the thread count.
#pragma once

#include "edgegroups/edgegroups.h"
#include "engine/case_table.h"
#include "engine/cut_policy.h"

namespace eg {

struct MarchingCubesParams {
  const CaseTable* table = nullptr;  // null: the classic table
  double isovalue = 0.0;
  bool normals = false;
  bool face_groups = false;  // fill Mesh::face_groups
  int threads = 0;  // 0: all hardware threads
  CutPolicy cut;    // where each active edge's vertex goes
  ProgressCallback progress;
  ExtractStats* stats = nullptr;  // optional: what the cut policy's guards did
};

// Throws eg::Error(Unsupported) when the mesh would need more than 2^32 - 1 vertices
// and eg::Error(Cancelled) when progress returns false.
Mesh marching_cubes(const VolumeView& volume, const MarchingCubesParams& params);

}  // namespace eg
