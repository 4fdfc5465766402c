# Finds OpenVDB the way Debian ships it: no CMake config file, only a FindOpenVDB.cmake
# module in the library's cmake folder, which also sets BUILD_SHARED_LIBS=ON in the
# caller's scope (restored here). Used by the build and by the installed package's
# config, so it names no absolute path: the module is searched below the usual prefixes.
find_path(EG_OPENVDB_MODULE_DIR FindOpenVDB.cmake
  PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB lib64/cmake/OpenVDB)
if(NOT EG_OPENVDB_MODULE_DIR)
  message(FATAL_ERROR "FindOpenVDB.cmake not found: install libopenvdb-dev (and libboost-iostreams-dev)")
endif()
list(APPEND CMAKE_MODULE_PATH ${EG_OPENVDB_MODULE_DIR})
set(_eg_saved_build_shared_libs ${BUILD_SHARED_LIBS})
find_package(OpenVDB REQUIRED)
set(BUILD_SHARED_LIBS ${_eg_saved_build_shared_libs})
# Blosc, which OpenVDB uses: the .vdb check decompresses the chunks OpenVDB would throw
# on half way through building a tree (io/vdb_validate.cpp). FindOpenVDB defines
# Blosc::blosc when its OpenVDB was built with Blosc (Debian's is); else its FindBlosc does.
if(NOT TARGET Blosc::blosc)
  find_package(Blosc REQUIRED)
endif()
