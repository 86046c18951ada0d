# The Octave interface (docs/octave.md): MEX functions built with Debian's mkoctfile
# (octave-dev) when it is present. The same sources build as MATLAB mex files.
find_program(SENSE_MKOCTFILE mkoctfile)
find_program(SENSE_OCTAVE_CLI octave-cli)
if(NOT SENSE_MKOCTFILE OR NOT SENSE_OCTAVE_CLI)
  message(STATUS "sense: no mkoctfile/octave-cli (Debian's octave-dev): the Octave interface is not built")
  return()
endif()

set(SENSE_OCTAVE_DIR "${CMAKE_BINARY_DIR}/octave" CACHE INTERNAL "the MEX functions in the build tree")
set(functions sense_load sense_actions sense_simulate sense_step)
set(outputs)
foreach(f IN LISTS functions)
  set(out "${SENSE_OCTAVE_DIR}/${f}.mex")
  # The build tree finds the engine in ../lib, an installation (share/sense/octave) in ../../../lib;
  # mkoctfile runs the linker through a shell, hence the escaped $ORIGIN.
  add_custom_command(OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${SENSE_OCTAVE_DIR}"
    COMMAND ${CMAKE_COMMAND} -E env "CXXFLAGS=-std=c++20 -O2 -Wall -Wextra"
            ${SENSE_MKOCTFILE} --mex -o "${out}" "${CMAKE_CURRENT_SOURCE_DIR}/${f}.cpp"
            -I${PROJECT_SOURCE_DIR}/engine/include -I${CMAKE_BINARY_DIR}/engine/generated
            -I${PROJECT_SOURCE_DIR}/plugins/include -L$<TARGET_FILE_DIR:sense_engine> -lsense-engine
            "-Wl,-rpath,\\$ORIGIN/../lib:\\$ORIGIN/../../../${CMAKE_INSTALL_LIBDIR}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${f}.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/mex_support.hpp" sense_engine
    COMMENT "mkoctfile --mex ${f}.cpp"
    VERBATIM)
  list(APPEND outputs "${out}")
endforeach()
add_custom_target(sense_octave ALL DEPENDS ${outputs})
install(FILES ${outputs} DESTINATION ${CMAKE_INSTALL_DATADIR}/sense/octave)
