cmake_minimum_required(VERSION 3.25)
project(sense VERSION 0.1.0 DESCRIPTION "Controller synthesis for networked control systems" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SENSE_BUILD_TESTS "Build the test suite" ON)
option(SENSE_BUILD_CLI_TESTS "Build the CLI, plugin and code-generation tests (with SENSE_BUILD_TESTS)" ON)
option(SENSE_BUILD_BENCH "Build the benchmarks" ON)
option(SENSE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SENSE_FUZZ "clang: ASan + UBSan with libFuzzer coverage everywhere, and the fuzz targets of tests/fuzz (the asan preset, docs/fuzzing.md)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(SensePlugin)

# All dependencies are Debian 12 packages (scripts/install-deps.sh); nothing is downloaded.
find_package(BuDDy REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus 3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
if(SENSE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SENSE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SENSE_FUZZ needs clang (libFuzzer): cmake --preset asan")
  endif()
  # Coverage for libFuzzer in every target; only the fuzz executables link its main (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Binaries find libsense-engine.so next to them in the build tree and in ../lib when installed.
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

add_subdirectory(engine)
add_subdirectory(plants)
add_subdirectory(rules)
add_subdirectory(specs)
add_subdirectory(backends)
add_subdirectory(apps)
add_subdirectory(python)
add_subdirectory(octave)
add_subdirectory(ns3)
add_subdirectory(mpi)

# The SDK as a CMake package: find_package(sense) gives sense::engine and
# sense_add_plugin() to build plugins out of tree (docs/writing-a-plugin.md).
include(CMakePackageConfigHelpers)
set(SENSE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sense)
install(EXPORT senseTargets NAMESPACE sense:: DESTINATION ${SENSE_CMAKE_DIR})
configure_package_config_file(cmake/senseConfig.cmake.in "${CMAKE_BINARY_DIR}/senseConfig.cmake"
  INSTALL_DESTINATION ${SENSE_CMAKE_DIR})
write_basic_package_version_file("${CMAKE_BINARY_DIR}/senseConfigVersion.cmake" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/senseConfig.cmake" "${CMAKE_BINARY_DIR}/senseConfigVersion.cmake"
  cmake/FindBuDDy.cmake cmake/SensePlugin.cmake DESTINATION ${SENSE_CMAKE_DIR})

if(SENSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SENSE_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(SENSE_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
