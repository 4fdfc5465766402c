# How every target of the project is built: one place for warnings and the layer rule.

# Warnings for our own code (per target, not global, so that a consumer of the
# installed package does not inherit them).
function(eg_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endfunction()

# A layer of the library: a static library of DIR/*.cpp that may include only the layers
# listed in ALLOWS (and the public header). The rule is checked before the layer
# compiles, so a wrong-way include fails the build with the file and the include.
#   eg_add_layer(NAME edgegroups_io DIR io ALLOWS engine LINKS ...)
function(eg_add_layer)
  cmake_parse_arguments(L "" "NAME;DIR" "ALLOWS;PUBLIC_LINKS;PRIVATE_LINKS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${L_DIR}/*.cpp)
  file(GLOB headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${L_DIR}/*.h ${PROJECT_SOURCE_DIR}/${L_DIR}/*.inc
       ${PROJECT_SOURCE_DIR}/${L_DIR}/*/*.inc)
  add_library(${L_NAME} STATIC ${sources})
  target_include_directories(${L_NAME}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
    PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_features(${L_NAME} PUBLIC cxx_std_17)
  # No fused multiply-adds behind the code's back: the scalar and the vectorized loops,
  # and every CPU, give the same floating-point results (engine/vertex_placement.h). And
  # no errno from sqrt and no trapping floating-point operations, which nothing relies
  # on and which keep loops from vectorizing (results are unchanged);
  # `omp simd` loops are vectorized (OpenMP's SIMD pragmas only: no OpenMP runtime).
  target_compile_options(${L_NAME} PRIVATE -ffp-contract=off -fno-math-errno -fno-trapping-math -fopenmp-simd)
  target_link_libraries(${L_NAME} PUBLIC ${L_PUBLIC_LINKS} PRIVATE ${L_PRIVATE_LINKS})
  eg_warnings(${L_NAME})

  set(allowed ${L_DIR} ${L_ALLOWS} edgegroups)
  set(stamp ${CMAKE_CURRENT_BINARY_DIR}/layer_${L_DIR}.ok)
  add_custom_command(OUTPUT ${stamp}
    COMMAND ${CMAKE_COMMAND} -DLAYER=${L_DIR} "-DALLOWED=${allowed}" "-DFILES=${sources};${headers}"
            -DSTAMP=${stamp} -P ${PROJECT_SOURCE_DIR}/cmake/check_layer.cmake
    DEPENDS ${sources} ${headers} ${PROJECT_SOURCE_DIR}/cmake/check_layer.cmake
    COMMENT "Checking the includes of layer ${L_DIR}/" VERBATIM)
  add_custom_target(${L_NAME}_layer_check DEPENDS ${stamp})
  add_dependencies(${L_NAME} ${L_NAME}_layer_check)
endfunction()
