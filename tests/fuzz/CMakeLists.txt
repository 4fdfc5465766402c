# The fuzz harnesses (fuzz_<target>.cpp; fuzz_vdb.cpp serves two targets).
# - EG_FUZZ=ON (clang, `make fuzz`): libFuzzer executables fuzz_<target>.
# - Otherwise (the normal and sanitizer builds): fuzz_<target>_replay runs the target's
#   corpus (corpus/<target>: seeds and every crash found) once, as the ctest test
#   fuzz_regression.<target>.
set(EG_FUZZ_TARGETS raw nrrd nhdr mhd vdb_tiled vdb_plain ply obj stl drc glb options)

foreach(target ${EG_FUZZ_TARGETS})
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  if(target MATCHES "^vdb_")
    set(source ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_vdb.cpp)
  endif()
  if(EG_FUZZ)
    add_executable(fuzz_${target} ${source})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    set(exe fuzz_${target})
  else()
    add_executable(fuzz_${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp ${source})
    add_test(NAME fuzz_regression.${target} COMMAND fuzz_${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(fuzz_regression.${target} PROPERTIES TIMEOUT 300)
    set(exe fuzz_${target}_replay)
  endif()
  target_link_libraries(${exe} PRIVATE edgegroups_internal)
  target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR})
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endforeach()
