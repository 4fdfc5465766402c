cmake_minimum_required(VERSION 3.20)
project(edgegroups VERSION 0.1.0 LANGUAGES CXX)

# Every target is built the same way; options a user may want to change are here.
option(EG_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EG_BUILD_BENCH "Build the benchmarks (bench/)" ON)
option(EG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The libFuzzer build (`make fuzz`, tests/fuzz/): clang only; the library and the fuzz
# harnesses instrumented for libFuzzer, ASan and UBSan; no tests, benchmarks or CLI.
option(EG_FUZZ "Build the libFuzzer harnesses of tests/fuzz (needs clang)" OFF)
set(EG_BUILD_PYTHON AUTO CACHE STRING "Build the Python module (python/): AUTO when Python 3 and pybind11 are found, ON, OFF")
set_property(CACHE EG_BUILD_PYTHON PROPERTY STRINGS AUTO ON OFF)
set(EG_BUILD_MPI AUTO CACHE STRING "Build edgegroups-mpi (mpi/, tools/mpi/): AUTO when MPI is found, ON, OFF")
set_property(CACHE EG_BUILD_MPI PROPERTY STRINGS AUTO ON OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(EG_SANITIZE)
  # No vptr check: oneTBB 2021.8's flow graph casts each finished graph task to its own
  # type after its destructor ran (graph_task finalize in _flow_graph_impl.h), which the
  # check reports as a downcast to an invalid vptr; the runtime cannot suppress a report
  # whose object has no valid vptr, and GCC has no ignore-list.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

if(EG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EG_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # vptr off as for EG_SANITIZE (oneTBB's flow graph). -Wno-pass-failed: at -O1 with the
  # sanitizers clang cannot vectorize the kernels' `omp simd` loops and says so for each.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g -Wno-pass-failed)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(EdgegroupsTargets)  # eg_add_layer, eg_warnings

# oneTBB first, so its real targets win over OpenVDB's bundled FindTBB (docs/dependencies.md).
find_package(TBB 2021 CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)  # .drc mesh files (io/mesh_draco.cpp)
include(EdgegroupsOpenVDB)           # .vdb volumes (io/vdb_*.cpp)

# ---- the library, one static library per layer -------------------------------------
#   edgegroups_engine  engine/  algorithms on memory: kernels, tables, cut policies, repair,
#                               analysis, brick layout. No files, no scheduling.
#   edgegroups_io      io/      files: volume readers and sources, mesh writers and sinks, .vdb
#   edgegroups_accel   accel/   scheduling: the in-core entry points (one oneTBB arena over the
#                               kernels) and the out-of-core pipeline
#   edgegroups         the public target: all three behind include/edgegroups/edgegroups.h
# A layer may include only the layers below it (checked before it compiles).
eg_add_layer(NAME edgegroups_engine DIR engine
  PUBLIC_LINKS TBB::tbb)
eg_add_layer(NAME edgegroups_io DIR io ALLOWS engine
  PUBLIC_LINKS edgegroups_engine
  PRIVATE_LINKS ZLIB::ZLIB draco::draco OpenVDB::openvdb Blosc::blosc $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
eg_add_layer(NAME edgegroups_accel DIR accel ALLOWS engine io
  PUBLIC_LINKS edgegroups_io edgegroups_engine)
target_compile_definitions(edgegroups_accel PRIVATE EG_VERSION="${PROJECT_VERSION}")

add_library(edgegroups INTERFACE)
add_library(edgegroups::edgegroups ALIAS edgegroups)
target_link_libraries(edgegroups INTERFACE edgegroups_accel edgegroups_io edgegroups_engine)

# Internal headers (engine/, io/, accel/) for the CLI, tests and benchmarks.
add_library(edgegroups_internal INTERFACE)
target_include_directories(edgegroups_internal INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(edgegroups_internal INTERFACE edgegroups TBB::tbb ZLIB::ZLIB OpenVDB::openvdb)

if(EG_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# ---- the CLI: tools/ on top of every layer -------------------------------------------
# The extract flags and the report text, shared by edgegroups and edgegroups-mpi.
set(EG_CLI_SHARED_SOURCES ${PROJECT_SOURCE_DIR}/tools/cli_extract_args.cpp
  ${PROJECT_SOURCE_DIR}/tools/cli_volume_args.cpp ${PROJECT_SOURCE_DIR}/tools/cli_report.cpp)
add_library(edgegroups_cli_shared STATIC ${EG_CLI_SHARED_SOURCES})
target_link_libraries(edgegroups_cli_shared PUBLIC edgegroups_internal CLI11::CLI11)
eg_warnings(edgegroups_cli_shared)
file(GLOB EG_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/cli_*.cpp)
list(REMOVE_ITEM EG_CLI_SOURCES ${EG_CLI_SHARED_SOURCES})
add_executable(edgegroups_cli ${PROJECT_SOURCE_DIR}/tools/edgegroups.cpp ${EG_CLI_SOURCES})
set_target_properties(edgegroups_cli PROPERTIES OUTPUT_NAME edgegroups
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(edgegroups_cli PRIVATE edgegroups_cli_shared nlohmann_json::nlohmann_json)
eg_warnings(edgegroups_cli)

# ---- edgegroups-mpi: extraction over the ranks of an MPI job, when MPI is found ---------
#   edgegroups_mpi   mpi/   partition, seam welding, collective output (above accel)
#   edgegroups-mpi   tools/mpi/edgegroups_mpi.cpp
if(EG_BUILD_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS CXX)
elseif(EG_BUILD_MPI STREQUAL "AUTO")
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND AND NOT EG_BUILD_MPI STREQUAL "OFF")
  eg_add_layer(NAME edgegroups_mpi DIR mpi ALLOWS engine io accel
    PUBLIC_LINKS edgegroups_accel MPI::MPI_CXX)
  add_executable(edgegroups_mpi_cli ${PROJECT_SOURCE_DIR}/tools/mpi/edgegroups_mpi.cpp)
  set_target_properties(edgegroups_mpi_cli PROPERTIES OUTPUT_NAME edgegroups-mpi
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_libraries(edgegroups_mpi_cli PRIVATE edgegroups_mpi edgegroups_cli_shared nlohmann_json::nlohmann_json)
  eg_warnings(edgegroups_mpi_cli)
  include(GNUInstallDirs)
  install(TARGETS edgegroups_mpi_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(EG_HAVE_MPI ON)
endif()

# Table generators and plotting helpers (tools/gen_*.cpp, tools/plot_*.cpp): one executable each.
file(GLOB EG_GENERATORS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/gen_*.cpp ${PROJECT_SOURCE_DIR}/tools/plot_*.cpp)
foreach(src ${EG_GENERATORS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE edgegroups_internal)
  eg_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
endforeach()

# ---- install: find_package(edgegroups) ----------------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS edgegroups edgegroups_accel edgegroups_io edgegroups_engine EXPORT edgegroupsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS edgegroups_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/edgegroups/edgegroups.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/edgegroups)
install(EXPORT edgegroupsTargets NAMESPACE edgegroups::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgegroups)
configure_package_config_file(cmake/edgegroupsConfig.cmake.in
  ${PROJECT_BINARY_DIR}/edgegroupsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgegroups)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/edgegroupsConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/edgegroupsConfig.cmake
  ${PROJECT_BINARY_DIR}/edgegroupsConfigVersion.cmake
  cmake/EdgegroupsOpenVDB.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgegroups)

# ---- tests and benchmarks ----------------------------------------------------------
if(EG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(EG_BUILD_PYTHON STREQUAL "AUTO" OR EG_BUILD_PYTHON)
  add_subdirectory(python)  # after enable_testing(): it registers the pytest suite
endif()
