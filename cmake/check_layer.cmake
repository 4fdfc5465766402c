cmake_minimum_required(VERSION 3.20)
# Fails the build when a file of one layer includes a header of a layer it may not use.
# Run as: cmake -DLAYER=io -DALLOWED="io;engine;edgegroups" -DFILES="a.cpp;b.h" -DSTAMP=out -P check_layer.cmake
# Includes are matched by their first path component ("engine/x.h" is layer engine;
# "edgegroups/edgegroups.h" is the public header).
set(problems "")
foreach(file IN LISTS FILES)
  file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  foreach(line IN LISTS lines)
    if(line MATCHES "#[ \t]*include[ \t]*\"([A-Za-z0-9_]+)/([^\"]+)\"")
      set(target_layer "${CMAKE_MATCH_1}")
      if(NOT target_layer IN_LIST ALLOWED)
        string(APPEND problems "\n  ${file}: includes \"${CMAKE_MATCH_1}/${CMAKE_MATCH_2}\"")
      endif()
    endif()
  endforeach()
endforeach()
if(problems)
  string(REPLACE ";" ", " allowed_text "${ALLOWED}")
  message(FATAL_ERROR "layer '${LAYER}' may include only ${allowed_text}:${problems}")
endif()
file(WRITE "${STAMP}" "ok\n")
