# The out-of-tree plugin test (label `plugin`): install sense into a fresh
# prefix, build tests/plugin against it as a separate project, and run the
# installed sense-engine with the new plugin.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P run.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
set(build "${WORK_DIR}/build")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/plugin" -B "${build}" -G Ninja -DCMAKE_BUILD_TYPE=Release
    "-DCMAKE_PREFIX_PATH=${prefix}")
run(${CMAKE_COMMAND} --build "${build}")

set(engine "${prefix}/bin/sense-engine")
set(plugins "${build}/lib/sense/plugins")
run("${engine}" --plugin-path "${plugins}" plugins)
if(NOT out MATCHES "plant +drift +loaded")
  message(FATAL_ERROR "the third-party plugin was not loaded:\n${out}")
endif()
if(NOT out MATCHES "plant +dcdc +loaded")
  message(FATAL_ERROR "the installed plugins were not found next to the installed engine:\n${out}")
endif()
run("${engine}" --plugin-path "${plugins}" abstract --json "${SOURCE_DIR}/tests/plugin/drift.toml" -o "${WORK_DIR}/drift.sense")
# With speed 0 and widening 0 (options of the plugin): x' = x + u, one successor; every pair
# but (0, -1) and (9, 1) stays inside [0, 9]: 10 * 3 - 2 = 28 transitions.
if(NOT out MATCHES "\"transitions\": 28" OR NOT out MATCHES "\"deterministic\": true")
  message(FATAL_ERROR "unexpected abstraction of the third-party plant:\n${out}")
endif()
# The third-party rule expands the third-party plant: one state slot and one
# input slot, state (x1, u1), the plant moving with u1; each of the plant's 28
# transitions goes with any of the 3 new actions: 84.
run("${engine}" --plugin-path "${plugins}" expand "${WORK_DIR}/drift.sense" --rule passthrough --delays 1,1
    -o "${WORK_DIR}/drift-ncs.sense" --json)
if(NOT out MATCHES "\"transitions\": 84")
  message(FATAL_ERROR "unexpected expansion by the third-party rule:\n${out}")
endif()
message(STATUS "third-party plugins built against the installed SDK and used by the CLI")
