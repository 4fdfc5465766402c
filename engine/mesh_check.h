// One check of a caller's mesh before code indexes positions by its triangles blindly.
#pragma once

#include <string>

#include "edgegroups/edgegroups.h"

namespace eg {

// Throws Error(InvalidArgument) "<context>: problem" when the buffers are not whole
// triples, the normals, values or face groups do not match, or a triangle uses a vertex the
// mesh does not have.
void check_mesh(const Mesh& mesh, const std::string& context);

}  // namespace eg
