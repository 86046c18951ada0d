# sense-engine-mpi: the plant abstraction over MPI ranks (docs/cluster.md), built when an
# MPI implementation is found (Debian: libopenmpi-dev). A binary of its own, not a mode of
# sense-engine: linking MPI into the CLI would make every user install and start an MPI
# runtime for a feature only clusters use.
set(SENSE_MPI AUTO CACHE STRING "Build sense-engine-mpi: AUTO (when MPI is found), ON, OFF")
set_property(CACHE SENSE_MPI PROPERTY STRINGS AUTO ON OFF)
if(SENSE_MPI STREQUAL "OFF")
  return()
endif()
find_package(MPI COMPONENTS CXX QUIET)
if(NOT MPI_CXX_FOUND)
  if(SENSE_MPI STREQUAL "ON")
    message(FATAL_ERROR "SENSE_MPI=ON but no MPI was found (apt-get install libopenmpi-dev)")
  endif()
  message(STATUS "sense-engine-mpi: MPI not found (libopenmpi-dev), not built")
  return()
endif()
message(STATUS "sense-engine-mpi: built against MPI ${MPI_CXX_VERSION}")
find_program(SENSE_MPIEXEC NAMES mpirun mpiexec)
find_package(fmt REQUIRED)
add_executable(sense-engine-mpi main.cpp)
target_link_libraries(sense-engine-mpi PRIVATE MPI::MPI_CXX sense::engine Boost::program_options fmt::fmt)
install(TARGETS sense-engine-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
