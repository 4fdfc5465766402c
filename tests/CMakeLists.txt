find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# One test executable per tests/test_<stage>.cpp.
file(GLOB EG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${EG_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
  target_link_libraries(${name} PRIVATE edgegroups_internal GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    EG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EG_BINARY_DIR="${PROJECT_BINARY_DIR}"
    EG_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    EG_CLI="$<TARGET_FILE:edgegroups_cli>")
  if(EG_SANITIZE)
    target_compile_definitions(${name} PRIVATE EG_TEST_SANITIZE)
  endif()
  add_dependencies(${name} edgegroups_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
