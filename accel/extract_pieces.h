// `edgegroups extract --pieces` (docs/neuroglancer_pieces.md): eg::extract_files with
// each isovalue's output a directory in neuroglancer's precomputed multi-resolution mesh
// format (io/precomputed_mesh.h), one Draco fragment per brick.
#pragma once

#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

// As extract_files, always out of core, with job.output naming the directory (created
// when missing; "{iso}" for several isovalues). Fragments carry positions only
// (job.write.draco_bits 10 or 16): normals, face groups or values throw
// Error(InvalidArgument); the repair pass on a box (which crops the mesh it repairs, so
// its triangles are no longer the bricks') and cells other than cubes throw
// Error(Unsupported), before any work. In the default mode the fragments hold the
// repaired mesh: the pass keeps each cell's triangle count and order, so each brick's
// triangles are the unrepaired run's, moved (and, with the dynamic table,
// re-triangulated within their cells). The welded mesh is held in memory while its
// fragments are encoded (as for .drc output).
std::vector<ExtractReport> extract_pieces_files(const FileExtraction& job);

}  // namespace eg
