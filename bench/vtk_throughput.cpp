// Throughput of VTK's vtkFlyingEdges3D, the peer for eg_throughput (bench/README.md).
// Prints one JSON line with the same fields, plus the SMP backend in use.
//
// The input is loaded exactly as for eg_throughput (eg::read_volume, or the shared
// synthetic generators) and handed to VTK without a copy: the data array borrows the
// buffer (SetVoidArray with save = 1, so VTK never frees it).
//
// This is the only translation unit that includes VTK headers.
#include "bench_common.h"

#include <edgegroups/edgegroups.h>

#include <vtkDataArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSMPTools.h>
#include <vtkSmartPointer.h>
#include <vtkType.h>
#include <vtkVersion.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <stdexcept>

namespace {

int vtk_type(eg::VoxelType type) {
  switch (type) {
    case eg::VoxelType::UInt8: return VTK_UNSIGNED_CHAR;
    case eg::VoxelType::Int8: return VTK_SIGNED_CHAR;
    case eg::VoxelType::UInt16: return VTK_UNSIGNED_SHORT;
    case eg::VoxelType::Int16: return VTK_SHORT;
    case eg::VoxelType::UInt32: return VTK_UNSIGNED_INT;
    case eg::VoxelType::Int32: return VTK_INT;
    case eg::VoxelType::Float32: return VTK_FLOAT;
    case eg::VoxelType::Float64: return VTK_DOUBLE;
  }
  throw std::runtime_error("unsupported voxel type");
}

}  // namespace

int main(int argc, char** argv) {
  const char* program = "vtk_throughput";
  const egbench::Options options = egbench::parse_options(argc, argv, program);
  try {
    if (options.table != "classic") throw std::runtime_error("--table: VTK has only its classic table");
    egbench::Input input = egbench::load_input(options);
    if (options.complement) egbench::complement_in_place(input);
    const eg::VolumeView& v = input.view;
    for (int i = 0; i < 3; ++i) {
      if (v.dims[i] > std::numeric_limits<int>::max()) throw std::runtime_error("dims too large for VTK");
    }

    // 0 lets the backend choose (all hardware threads), as for ExtractOptions.threads.
    vtkSMPTools::Initialize(options.threads);
    const std::string backend = vtkSMPTools::GetBackend() ? vtkSMPTools::GetBackend() : "?";
    const int smp_threads = vtkSMPTools::GetEstimatedNumberOfThreads();

    // Wrap the buffer: no copy, VTK does not own it.
    vtkSmartPointer<vtkDataArray> scalars =
        vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(vtk_type(v.type)));
    scalars->SetNumberOfComponents(1);
    scalars->SetVoidArray(const_cast<void*>(v.data), static_cast<vtkIdType>(v.voxel_count()),
                          /*save=*/1);
    scalars->SetName("scalars");
    const bool zero_copy = scalars->GetVoidPointer(0) == v.data;

    vtkNew<vtkImageData> image;
    image->SetDimensions(static_cast<int>(v.dims[0]), static_cast<int>(v.dims[1]),
                         static_cast<int>(v.dims[2]));
    image->SetSpacing(v.spacing[0], v.spacing[1], v.spacing[2]);
    image->SetOrigin(v.origin[0], v.origin[1], v.origin[2]);
    image->GetPointData()->SetScalars(scalars);

    egbench::Runs runs;
    std::int64_t triangles = -1, vertices = -1;
    bool consistent = true;
    double total = 0.0;
    for (int r = 0; egbench::another_run(options, r, total); ++r) {
      // A fresh filter per run, so every run allocates its output as eg::extract does.
      vtkSmartPointer<vtkFlyingEdges3D> fe = vtkSmartPointer<vtkFlyingEdges3D>::New();
      fe->SetInputData(image);
      fe->SetNumberOfContours(1);
      fe->SetValue(0, input.iso);
      fe->ComputeNormalsOff();
      fe->ComputeGradientsOff();
      fe->ComputeScalarsOff();
      fe->InterpolateAttributesOff();

      const double c0 = egbench::process_cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      fe->Update();
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = egbench::process_cpu_seconds();
      runs.seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
      total += runs.seconds.back();
      runs.cpu_seconds.push_back(c1 - c0);

      vtkPolyData* out = fe->GetOutput();
      const auto tri = static_cast<std::int64_t>(out->GetNumberOfPolys());
      const auto vert = static_cast<std::int64_t>(out->GetNumberOfPoints());
      if (r > 0 && (tri != triangles || vert != vertices)) consistent = false;
      triangles = tri;
      vertices = vert;
      // The filter and its output are freed here, outside the timed region.
    }

    const int threads = options.threads > 0 ? options.threads : smp_threads;
    egbench::JsonLine json =
        egbench::result_json("vtkFlyingEdges3D", input, threads, triangles, vertices, runs);
    json.add("version", vtkVersion::GetVTKVersion())
        .add("consistent", consistent)
        .add("smp_backend", backend)
        .add("smp_threads", smp_threads)
        .add("zero_copy", zero_copy)
        .add("id_bits", static_cast<int>(8 * sizeof(vtkIdType)));
    std::printf("%s\n", json.str().c_str());
    return consistent ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}
