# sense-ns3: the closed loop over an ns-3 network (docs/simulation.md), built
# when Debian's ns-3 (libns3-dev) is installed. Its CMake package is broken on
# Debian 12 (it names helper programs the package does not ship) and its
# pkg-config files name -dev packages it does not depend on, so the libraries
# are found directly. ns-3.37's headers do not compile as C++20: the ns-3 side
# is its own C++17 library with a plain interface (channel_simulation.hpp).
set(SENSE_NS3 AUTO CACHE STRING "Build sense-ns3: AUTO (when ns-3 is found), ON, OFF")
set_property(CACHE SENSE_NS3 PROPERTY STRINGS AUTO ON OFF)
if(SENSE_NS3 STREQUAL "OFF")
  return()
endif()

set(SENSE_NS3_MODULES core network csma point-to-point internet applications wifi mobility traffic-control)
set(SENSE_NS3_LIBRARIES "")
find_path(SENSE_NS3_INCLUDE_DIR ns3/core-module.h)
foreach(module IN LISTS SENSE_NS3_MODULES)
  find_library(SENSE_NS3_LIB_${module} NAMES ns3-${module} ns3.37-${module})
  if(NOT SENSE_NS3_LIB_${module})
    set(SENSE_NS3_MISSING ${module})
  endif()
  list(APPEND SENSE_NS3_LIBRARIES ${SENSE_NS3_LIB_${module}})
endforeach()
if(SENSE_NS3_MISSING OR NOT SENSE_NS3_INCLUDE_DIR)
  if(SENSE_NS3 STREQUAL "ON")
    message(FATAL_ERROR "SENSE_NS3=ON but ns-3 is not installed (apt-get install libns3-dev)")
  endif()
  message(STATUS "sense-ns3: ns-3 not found (libns3-dev), not built")
  return()
endif()
message(STATUS "sense-ns3: built against ns-3 in ${SENSE_NS3_INCLUDE_DIR}")

add_library(sense_ns3_channel STATIC channel_simulation.cpp)
set_target_properties(sense_ns3_channel PROPERTIES CXX_STANDARD 17)
target_include_directories(sense_ns3_channel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(sense_ns3_channel SYSTEM PRIVATE ${SENSE_NS3_INCLUDE_DIR})
target_link_libraries(sense_ns3_channel PRIVATE ${SENSE_NS3_LIBRARIES})
# ns-3's headers warn under our flags; they are not ours to fix.
target_compile_options(sense_ns3_channel PRIVATE -Wno-pedantic -Wno-unused-parameter)

find_package(fmt REQUIRED)
add_executable(sense-ns3 main.cpp channel_config.cpp co_simulation.cpp calibration.cpp packet_statistics.cpp)
target_link_libraries(sense-ns3 PRIVATE sense_ns3_channel sense_reports sense::engine Boost::program_options fmt::fmt
                      tomlplusplus::tomlplusplus)
install(TARGETS sense-ns3 RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
