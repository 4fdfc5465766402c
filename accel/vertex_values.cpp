// eg::add_vertex_values: a second volume sampled at every vertex (engine/vertex_values.h).
#include "edgegroups/edgegroups.h"
#include "engine/isovalue_error.h"
#include "engine/vertex_values.h"

namespace eg {

void add_vertex_values(Mesh& mesh, const VolumeView& values) {
  values.validate();
  if (mesh.positions.size() % 3 != 0)
    throw Error(ErrorCode::InvalidArgument, "add_vertex_values: positions is not a multiple of 3 floats");
  Buffer<float> out(mesh.vertex_count());
  vertex_values(mesh.positions.data(), mesh.vertex_count(), SampleBox{values, {0, 0, 0}, values.dims}, out.data(),
                /*world=*/true);
  mesh.values = std::move(out);
}

}  // namespace eg
