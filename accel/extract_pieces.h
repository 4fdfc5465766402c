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
// Error(InvalidArgument); the repair pass, whose pieces are not bricks, and cells other
// than cubes throw Error(Unsupported), before any work. The welded mesh is held in
// memory while its fragments are encoded (as for .drc output).
std::vector<ExtractReport> extract_pieces_files(const FileExtraction& job);

}  // namespace eg
