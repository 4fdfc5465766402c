find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

set(EG_TEST_DEFINITIONS
  EG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  EG_BINARY_DIR="${PROJECT_BINARY_DIR}"
  EG_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  EG_CLI="$<TARGET_FILE:edgegroups_cli>")

# Helpers shared by every test, compiled once.
add_library(eg_test_support STATIC support/test_support.cpp)
target_link_libraries(eg_test_support PUBLIC edgegroups_internal)
target_include_directories(eg_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(eg_test_support PRIVATE ${EG_TEST_DEFINITIONS})

# One test executable per tests/test_<stage>.cpp.
file(GLOB EG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(NOT EG_HAVE_MPI)
  list(REMOVE_ITEM EG_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.cpp)
endif()
foreach(src ${EG_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE eg_test_support GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE ${EG_TEST_DEFINITIONS})
  if(EG_SANITIZE)
    target_compile_definitions(${name} PRIVATE EG_TEST_SANITIZE)
  endif()
  add_dependencies(${name} edgegroups_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# test_draco decodes our .drc files with the Draco library itself.
target_link_libraries(test_draco PRIVATE draco::draco)
# test_pieces (and test_mpi) decode neuroglancer fragments as neuroglancer does.
target_link_libraries(test_pieces PRIVATE draco::draco)

# test_mpi runs edgegroups-mpi under mpirun and the MPI layer's partition directly.
if(EG_HAVE_MPI)
  target_link_libraries(test_mpi PRIVATE edgegroups_mpi draco::draco)
  target_compile_definitions(test_mpi PRIVATE EG_MPI_CLI="$<TARGET_FILE:edgegroups_mpi_cli>"
    EG_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(test_mpi edgegroups_mpi_cli)
endif()

# The fuzz corpora replayed once each (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)
