# bench/ — built only when EG_BUILD_BENCH
#
# Throughput benchmarks (bench/README.md): eg_throughput (our engine), vdb_throughput
# (OpenVDB's volumeToMesh; OpenVDB is a dependency of the library anyway) and, only when
# a VTK with vtkFlyingEdges3D is installed, vtk_throughput. VTK is bench-only: when it is
# missing, the VTK side is skipped quietly and nothing else changes.
option(EG_BENCH_VTK "Build the VTK comparison (bench/vtk_throughput) when VTK is found" ON)

# Command line, input loading, timing and JSON; the synthetic fields. One compiled copy,
# linked into every throughput binary, so their synthetic inputs are bit-identical.
add_library(eg_bench_common STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/bench_common.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_fields.cpp)
target_include_directories(eg_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(eg_bench_common PUBLIC edgegroups::edgegroups)

add_executable(eg_throughput ${CMAKE_CURRENT_SOURCE_DIR}/eg_throughput.cpp)
target_link_libraries(eg_throughput PRIVATE eg_bench_common edgegroups_internal)

# The only translation unit with OpenVDB's VolumeToMesh.h (heavy to compile).
add_executable(vdb_throughput ${CMAKE_CURRENT_SOURCE_DIR}/vdb_throughput.cpp)
target_link_libraries(vdb_throughput PRIVATE eg_bench_common OpenVDB::openvdb TBB::tbb)

if(EG_BENCH_VTK)
  find_package(VTK 9 QUIET COMPONENTS CommonCore CommonDataModel CommonExecutionModel CommonMisc FiltersCore)
  if(VTK_FOUND)
    # One translation unit includes VTK headers; our library is linked only for reading.
    add_executable(vtk_throughput ${CMAKE_CURRENT_SOURCE_DIR}/vtk_throughput.cpp)
    target_link_libraries(vtk_throughput PRIVATE eg_bench_common
      VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::CommonMisc
      VTK::FiltersCore)
    vtk_module_autoinit(TARGETS vtk_throughput
      MODULES VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::CommonMisc
      VTK::FiltersCore)
    message(STATUS "bench: VTK ${VTK_VERSION} found; building vtk_throughput")
  else()
    message(STATUS "bench: VTK not found; skipping vtk_throughput")
  endif()
endif()

# The out-of-core benchmarks' synthetic volumes (bench/out_of_core.sh).
add_executable(gen_gaussian_volume ${CMAKE_CURRENT_SOURCE_DIR}/gen_gaussian_volume.cpp)
target_link_libraries(gen_gaussian_volume PRIVATE edgegroups_internal)

# Draco against binary PLY: size and write time of one mesh (bench/draco_report.sh).
add_executable(draco_size ${CMAKE_CURRENT_SOURCE_DIR}/draco_size.cpp)
target_link_libraries(draco_size PRIVATE edgegroups::edgegroups)

# The repair margin of regions of interest (bench/results/box_margin.md).
add_executable(box_margin ${CMAKE_CURRENT_SOURCE_DIR}/box_margin.cpp)
target_link_libraries(box_margin PRIVATE edgegroups_internal)

# The measured cost of each active brick beside the partition's estimates
# (bench/brick_cost_balance.py, bench/results/scaling.md); mpi::brick_cost is in edgegroups_mpi.
if(TARGET edgegroups_mpi)
  add_executable(eg_brick_costs ${CMAKE_CURRENT_SOURCE_DIR}/brick_costs.cpp)
  target_link_libraries(eg_brick_costs PRIVATE edgegroups_mpi edgegroups_internal)
endif()
