# The Python package edgegroups (README, "Python"): the extension module _edgegroups
# (python/src, pybind11) beside the pure-Python files of python/edgegroups, assembled in
# ${PROJECT_BINARY_DIR}/python/edgegroups so that PYTHONPATH=build/python imports it.
# EG_BUILD_PYTHON: AUTO builds it when Python 3's headers and pybind11 are found, ON
# requires them (setup.py), OFF skips it. -DPython3_EXECUTABLE=... picks the interpreter
# (the Makefile passes Debian's /usr/bin/python3, setup.py its own); without it, and
# outside a virtual environment, the system's under /usr, whose numpy and pytest the tests
# use, rather than whichever python3 comes first on PATH.
if(NOT EG_BUILD_PYTHON STREQUAL "AUTO")
  set(eg_python_required REQUIRED)
endif()
if(NOT DEFINED Python3_EXECUTABLE AND NOT DEFINED Python3_ROOT_DIR AND NOT DEFINED ENV{VIRTUAL_ENV})
  set(Python3_ROOT_DIR /usr)
endif()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module ${eg_python_required})
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG ${eg_python_required})
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "edgegroups Python module: skipped (needs python3-dev and pybind11-dev)")
  return()
endif()

set(EG_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/edgegroups)
file(GLOB EG_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (its link needs much memory and time for little gain here).
pybind11_add_module(_edgegroups MODULE NO_EXTRAS ${EG_PYTHON_SOURCES})
target_link_libraries(_edgegroups PRIVATE edgegroups_internal nlohmann_json::nlohmann_json)
eg_warnings(_edgegroups)
set_target_properties(_edgegroups PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${EG_PYTHON_PACKAGE_DIR})

# The pure-Python files, copied beside the module whenever they change.
set(eg_python_files __init__.py __init__.pyi py.typed)
set(eg_python_copies)
foreach(f ${eg_python_files})
  add_custom_command(OUTPUT ${EG_PYTHON_PACKAGE_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/edgegroups/${f} ${EG_PYTHON_PACKAGE_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/edgegroups/${f} VERBATIM)
  list(APPEND eg_python_copies ${EG_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(edgegroups_python_files ALL DEPENDS ${eg_python_copies})
add_dependencies(_edgegroups edgegroups_python_files)

# The pytest suite (python/tests), one ctest test per file, run by the same interpreter.
if(EG_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest"
    RESULT_VARIABLE eg_python_test_modules_missing OUTPUT_QUIET ERROR_QUIET)
  if(eg_python_test_modules_missing)
    message(STATUS "edgegroups Python tests: skipped (${Python3_EXECUTABLE} cannot import numpy and pytest)")
    return()
  endif()
  file(GLOB EG_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${EG_PYTHON_TESTS})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME python_${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest ${test_file} -q -p no:cacheprovider
      WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(python_${name} PROPERTIES TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;EG_SOURCE_DIR=${PROJECT_SOURCE_DIR};EG_BINARY_DIR=${PROJECT_BINARY_DIR};EG_SHARED_DATA_DIR=${PROJECT_SOURCE_DIR}/../shared/data")
  endforeach()
endif()
