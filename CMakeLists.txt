cmake_minimum_required(VERSION 3.20)
project(edgegroups VERSION 0.1.0 LANGUAGES CXX)

# Every target is built the same way; options a user may want to change are here.
option(EG_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EG_BUILD_BENCH "Build the benchmarks (bench/)" ON)
option(EG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The libFuzzer build (`make fuzz`, tests/fuzz/): clang only; the library and the fuzz
# harnesses instrumented for libFuzzer, ASan and UBSan; no tests, benchmarks or CLI.
option(EG_FUZZ "Build the libFuzzer harnesses of tests/fuzz (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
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
  # vptr off as for EG_SANITIZE (oneTBB's flow graph).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# oneTBB first, so its real targets win over OpenVDB's bundled FindTBB (notes/dependencies.md).
find_package(TBB 2021 CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)  # .drc mesh files (io/mesh_draco.cpp)
# OpenVDB (io/vdb_*.cpp) ships no config file on Debian, only a FindOpenVDB.cmake, which
# also sets BUILD_SHARED_LIBS=ON in our scope: restore it (notes/dependencies.md).
find_path(EG_OPENVDB_MODULE_DIR FindOpenVDB.cmake
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB /usr/local/lib/cmake/OpenVDB /usr/lib/cmake/OpenVDB
  NO_DEFAULT_PATH REQUIRED)
list(APPEND CMAKE_MODULE_PATH ${EG_OPENVDB_MODULE_DIR})
set(EG_SAVED_BUILD_SHARED_LIBS ${BUILD_SHARED_LIBS})
find_package(OpenVDB REQUIRED)
set(BUILD_SHARED_LIBS ${EG_SAVED_BUILD_SHARED_LIBS})
# Blosc, which OpenVDB uses: the .vdb check decompresses the chunks OpenVDB would throw
# on half way through building a tree (io/vdb_validate.cpp).
find_path(EG_BLOSC_INCLUDE_DIR blosc.h REQUIRED)
find_library(EG_BLOSC_LIBRARY blosc REQUIRED)

# ---- the library: engine/ (algorithms), io/ (files), accel/ (scheduling) -------------
file(GLOB EG_LIB_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/engine/*.cpp
  ${PROJECT_SOURCE_DIR}/io/*.cpp
  ${PROJECT_SOURCE_DIR}/accel/*.cpp)
add_library(edgegroups STATIC ${EG_LIB_SOURCES})
add_library(edgegroups::edgegroups ALIAS edgegroups)
target_include_directories(edgegroups
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(edgegroups PRIVATE TBB::tbb ZLIB::ZLIB draco::draco OpenVDB::openvdb ${EG_BLOSC_LIBRARY})
target_include_directories(edgegroups SYSTEM PRIVATE ${EG_BLOSC_INCLUDE_DIR})
target_compile_definitions(edgegroups PRIVATE EG_VERSION="${PROJECT_VERSION}")

# Internal headers (engine/, io/, accel/) for the CLI, tests and benchmarks.
add_library(edgegroups_internal INTERFACE)
target_include_directories(edgegroups_internal INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(edgegroups_internal INTERFACE edgegroups TBB::tbb ZLIB::ZLIB OpenVDB::openvdb)

if(EG_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# ---- the CLI -----------------------------------------------------------------------
file(GLOB EG_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/cli_*.cpp)
add_executable(edgegroups_cli ${PROJECT_SOURCE_DIR}/tools/edgegroups.cpp ${EG_CLI_SOURCES})
set_target_properties(edgegroups_cli PROPERTIES OUTPUT_NAME edgegroups
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(edgegroups_cli PRIVATE edgegroups_internal CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(edgegroups_cli PRIVATE EG_VERSION="${PROJECT_VERSION}")

# Table generators and plotting helpers (tools/gen_*.cpp, tools/plot_*.cpp): one executable each.
file(GLOB EG_GENERATORS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/gen_*.cpp ${PROJECT_SOURCE_DIR}/tools/plot_*.cpp)
foreach(src ${EG_GENERATORS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE edgegroups_internal)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
endforeach()

# ---- install: find_package(edgegroups) ----------------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS edgegroups EXPORT edgegroupsTargets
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
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/edgegroups)

# ---- tests and benchmarks ----------------------------------------------------------
if(EG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
