# The Python module (docs/python.md): built when Debian's pybind11-dev and python3-dev
# are present, for Debian's python3 (not a pyenv or venv interpreter first in PATH).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "sense: no pybind11 (Debian's pybind11-dev): the Python module is not built")
  return()
endif()
find_package(fmt REQUIRED)

set(SENSE_PYTHON_DIR "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL "the importable package in the build tree")
set(SENSE_PYTHON_EXECUTABLE "${Python_EXECUTABLE}" CACHE INTERNAL "the interpreter the module is built for")
pybind11_add_module(sense_python MODULE src/module.cpp)
set_target_properties(sense_python PROPERTIES
  OUTPUT_NAME _sense
  LIBRARY_OUTPUT_DIRECTORY "${SENSE_PYTHON_DIR}/sense"
  BUILD_RPATH "${CMAKE_BINARY_DIR}/lib"
  INSTALL_RPATH "$ORIGIN/../../..")
target_link_libraries(sense_python PRIVATE sense::engine fmt::fmt)

# The pure-Python part beside the extension, in the build tree and when installed.
set(sense_python_sources __init__.py plot.py)
foreach(f IN LISTS sense_python_sources)
  configure_file(sense/${f} "${SENSE_PYTHON_DIR}/sense/${f}" COPYONLY)
endforeach()
set(SENSE_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/sense")
install(TARGETS sense_python LIBRARY DESTINATION ${SENSE_PYTHON_INSTALL_DIR})
install(FILES sense/__init__.py sense/plot.py DESTINATION ${SENSE_PYTHON_INSTALL_DIR})
