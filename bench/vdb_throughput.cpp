// Throughput of OpenVDB's tools::volumeToMesh, a second peer for eg_throughput
// (bench/README.md). Prints one JSON line with the same fields, plus the grid's shape.
//
// The input is loaded exactly as for eg_throughput (eg::read_volume, or the shared
// synthetic generators), then copied into an openvdb::FloatGrid outside the timed region
// (copyFromDense with tolerance 0, background 0: every value is kept exactly; only
// voxels equal to 0 become inactive, which is how a CT volume is held in VDB). The spacing
// becomes the grid's linear transform. Each timed run meshes the grid into fresh point,
// triangle and quad lists with adaptivity 0. volumeToMesh puts one point in every cell
// the surface crosses and a quad across every crossing edge, so its triangle count,
// triangles + 2 * quads, is twice our vertex count, not our triangle count, where the
// surface stays inside the volume; where it reaches the volume's side, VDB also closes it
// against the background outside (more points and quads than we make there).
//
// This is the only translation unit that includes VolumeToMesh.h (heavy to compile).
#include "bench_common.h"

#include <edgegroups/edgegroups.h>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <stdexcept>
#include <vector>

namespace {

template <class T>
void copy_dense(const eg::VolumeView& v, openvdb::FloatGrid& grid) {
  const openvdb::CoordBBox box(openvdb::Coord(0, 0, 0),
                               openvdb::Coord(static_cast<int>(v.dims[0] - 1), static_cast<int>(v.dims[1] - 1),
                                              static_cast<int>(v.dims[2] - 1)));
  // LayoutXYZ: x fastest, as eg::VolumeView.
  const openvdb::tools::Dense<const T, openvdb::tools::LayoutXYZ> dense(box, static_cast<const T*>(v.data));
  openvdb::tools::copyFromDense(dense, grid, /*tolerance=*/0.0f);
}

// The volume as a FloatGrid with background 0 and the volume's spacing and origin.
openvdb::FloatGrid::Ptr to_grid(const eg::VolumeView& v) {
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
  switch (v.type) {
    case eg::VoxelType::UInt8: copy_dense<std::uint8_t>(v, *grid); break;
    case eg::VoxelType::Int8: copy_dense<std::int8_t>(v, *grid); break;
    case eg::VoxelType::UInt16: copy_dense<std::uint16_t>(v, *grid); break;
    case eg::VoxelType::Int16: copy_dense<std::int16_t>(v, *grid); break;
    case eg::VoxelType::Float32: copy_dense<float>(v, *grid); break;
    default: throw std::runtime_error(std::string("voxel type ") + eg::voxel_type_name(v.type) +
                                      " is not converted to a FloatGrid (exactly) here");
  }
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  m.preScale(openvdb::Vec3d(v.spacing[0], v.spacing[1], v.spacing[2]));
  m.postTranslate(openvdb::Vec3d(v.origin[0], v.origin[1], v.origin[2]));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
  return grid;
}

}  // namespace

int main(int argc, char** argv) {
  const char* program = "vdb_throughput";
  const egbench::Options options = egbench::parse_options(argc, argv, program);
  try {
    if (options.table != "classic") throw std::runtime_error("--table: volumeToMesh has no case table");
    if (options.complement) throw std::runtime_error("--complement: a check of VTK's case convention only");
    openvdb::initialize();
    egbench::Input input = egbench::load_input(options);
    const eg::VolumeView& v = input.view;
    for (int i = 0; i < 3; ++i) {
      if (v.dims[i] > std::numeric_limits<int>::max()) throw std::runtime_error("dims too large for OpenVDB");
    }
    const int threads = egbench::resolved_threads(options.threads);
    // One arena for the whole process, made before the clock (as vtkSMPTools::Initialize).
    tbb::task_arena arena(threads);
    openvdb::FloatGrid::Ptr grid;
    arena.execute([&] { grid = to_grid(v); });

    egbench::Runs runs;
    std::int64_t triangles = -1, vertices = -1, quads_last = 0, triangles_last = 0;
    bool consistent = true;
    double total = 0.0;
    for (int r = 0; egbench::another_run(options, r, total); ++r) {
      // Fresh outputs per run, as eg::extract and vtkFlyingEdges3D allocate theirs.
      std::vector<openvdb::Vec3s> points;
      std::vector<openvdb::Vec3I> tris;
      std::vector<openvdb::Vec4I> quads;
      const double c0 = egbench::process_cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      arena.execute([&] { openvdb::tools::volumeToMesh(*grid, points, tris, quads, input.iso); });
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = egbench::process_cpu_seconds();
      runs.seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
      total += runs.seconds.back();
      runs.cpu_seconds.push_back(c1 - c0);

      const auto tri = static_cast<std::int64_t>(tris.size() + 2 * quads.size());
      const auto vert = static_cast<std::int64_t>(points.size());
      if (r > 0 && (tri != triangles || vert != vertices)) consistent = false;
      triangles = tri;
      vertices = vert;
      quads_last = static_cast<std::int64_t>(quads.size());
      triangles_last = static_cast<std::int64_t>(tris.size());
      // The lists are freed here, outside the timed region.
    }

    egbench::JsonLine json =
        egbench::result_json("volumeToMesh", input, threads, triangles, vertices, runs);
    json.add("version", openvdb::getLibraryVersionString())
        .add("consistent", consistent)
        .add("quads", quads_last)
        .add("vdb_triangles", triangles_last)
        .add("active_voxels", static_cast<std::int64_t>(grid->activeVoxelCount()))
        .add("leaf_nodes", static_cast<std::int64_t>(grid->tree().leafCount()))
        .add("grid_bytes", static_cast<std::int64_t>(grid->memUsage()));
    std::printf("%s\n", json.str().c_str());
    return consistent ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}
