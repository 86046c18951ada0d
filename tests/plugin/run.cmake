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

# The third-party rule (bounded actuator losses, the actuator holding its input) and
# specification (reach and stay) through every stage: run (abstract, expand, synthesize,
# verify), simulate, explore, coverage, export and the generated remote controller.
run("${engine}" --plugin-path "${plugins}" -q run "${SOURCE_DIR}/tests/plugin/hold.toml" -o "${WORK_DIR}/hold")
set(hold "${WORK_DIR}/hold")
run("${engine}" --plugin-path "${plugins}" verify "${hold}/controller.sense" --json)
if(NOT out MATCHES "\"passed\": true" OR NOT out MATCHES "eventually in the target forever")
  message(FATAL_ERROR "verify did not check the third-party acceptance condition:\n${out}")
endif()
# Losses drawn up to the bound of one in a row: every run reaches [4, 6] and stays.
run("${engine}" --plugin-path "${plugins}" simulate "${hold}/controller.sense" --runs 1000 --dropouts 0.5
    -o "${WORK_DIR}/sim-within" --json)
if(NOT out MATCHES "\"violations\": 0," OR out MATCHES "\"actuator\": 0,")
  message(FATAL_ERROR "simulate within the loss bound:\n${out}")
endif()
# One loss more than the bound: the network leaves the model, and simulate finds it.
execute_process(COMMAND "${engine}" --plugin-path "${plugins}" simulate "${hold}/controller.sense" --runs 1000
                --dropouts 0.5 --loss-bound 0,2 -o "${WORK_DIR}/sim-beyond" --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR out MATCHES "\"violations\": 0,")
  message(FATAL_ERROR "simulate beyond the loss bound found no violation (${rc}):\n${out}\n${err}")
endif()
run("${engine}" --plugin-path "${plugins}" explore "${hold}/controller.sense" --state 0/0/0/0)
if(NOT out MATCHES "admissible action")
  message(FATAL_ERROR "explore of the third-party controller:\n${out}")
endif()
run("${engine}" --plugin-path "${plugins}" coverage "${hold}/controller.sense" --svg "${WORK_DIR}/hold.svg")
if(NOT out MATCHES "winning")
  message(FATAL_ERROR "coverage of the third-party controller:\n${out}")
endif()
run("${engine}" --plugin-path "${plugins}" -q export "${hold}/controller.sense" -f dot -o "${WORK_DIR}/hold.dot")
# The generated remote controller, compiled, in a closed loop with the plant and a lossy
# actuator channel (its own, written in C): it must reach [4, 6] and stay there.
run("${engine}" --plugin-path "${plugins}" -q codegen "${hold}/controller.sense" --backend c --name ctrl -o "${WORK_DIR}/gen")
run(cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -I "${WORK_DIR}/gen" -DPLANT_VALUES=1 -DACTION_VALUES=1
    "-DPLANT_STEP(x,u)=((x)[0]+=(u)[0])" "-DX0={0}" "-DU0={0}" -DSENSOR_MAX_DELAY=0 -DACTUATOR_DELAY=1
    -DACTUATOR_LOSSES=1 -DLOSS_PERCENT=50 -DTARGETS=1 "-DTARGET_LO={{4}}" "-DTARGET_HI={{6}}" -DEND_INSIDE
    -o "${WORK_DIR}/remote_loop" "${SOURCE_DIR}/tests/codegen/remote_loop.c" "${WORK_DIR}/gen/ctrl_remote.c" -lm)
run("${WORK_DIR}/remote_loop" 1000 100 1 7)
if(NOT out MATCHES "0 without an action, 0 with too few visits")
  message(FATAL_ERROR "the generated remote controller in its closed loop:\n${out}")
endif()
# A rule that declares no execution semantics is refused by simulate with one line.
run("${engine}" --plugin-path "${plugins}" -q expand "${WORK_DIR}/drift.sense" --rule passthrough --delays 1,1
    -o "${WORK_DIR}/pass.sense")
run("${engine}" --plugin-path "${plugins}" -q synthesize "${WORK_DIR}/pass.sense" --spec reach --target 5:6 -o "${WORK_DIR}/pass-c.sense")
execute_process(COMMAND "${engine}" --plugin-path "${plugins}" simulate "${WORK_DIR}/pass-c.sense" --problem "${SOURCE_DIR}/tests/plugin/drift.toml"
                --initial 0 -o "${WORK_DIR}/pass-sim" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "declares no execution semantics")
  message(FATAL_ERROR "simulate of a rule without execution semantics (${rc}):\n${out}\n${err}")
endif()
message(STATUS "the third-party rule and specification ran through every stage")
