// Binary glTF (.glb) meshes, plain and Draco-compressed: the input is the file. A mesh
// the reader returns must be well formed (every index in range, normals and values one
// per vertex, face groups one per triangle), or it is a reader bug.
#include "engine/mesh_check.h"
#include "io/mesh_formats.h"
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::expect_only_errors([&] {
    const Mesh mesh = io::read_glb("in.glb", std::string_view(reinterpret_cast<const char*>(data), size));
    try {
      check_mesh(mesh, "read_glb");
    } catch (const Error&) {
      std::abort();  // the reader returned a mesh it should have refused
    }
  });
  return 0;
}
