# libFuzzer targets (SENSE_FUZZ, the asan preset; docs/fuzzing.md). Each runs
# as a CTest test of label `fuzz` for a short fixed time on a copy of its seed
# corpus (corpus/<corpus>/, never written to); scripts/fuzz.sh runs them long.
set(SENSE_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs as a CTest test")

add_custom_target(sense_fuzz_targets)

# sense_fuzz_target(NAME CORPUS MAX_LEN): tests/fuzz/NAME.cpp, seeds in corpus/CORPUS.
function(sense_fuzz_target name corpus max_len)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)  # detail/archive_seal.hpp
  target_link_libraries(${name} PRIVATE sense::engine)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(sense_fuzz_targets ${name})
  add_test(NAME fuzz.${name}
    COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:${name}> -DCORPUS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/run/${name} -DMAX_LEN=${max_len} -DSECONDS=${SENSE_FUZZ_SECONDS}
            -DSUPPRESSIONS=${PROJECT_SOURCE_DIR}/tests/lsan.supp -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  math(EXPR timeout "${SENSE_FUZZ_SECONDS} + 100")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endfunction()

# The limits on input length (also in scripts/fuzz.sh): above the largest seed.
sense_fuzz_target(fuzz_archive archive 16384)
sense_fuzz_target(fuzz_archive_sealed archive 16384)
sense_fuzz_target(fuzz_problem problem 4096)
sense_fuzz_target(fuzz_state state 256)
sense_fuzz_target(fuzz_boxes boxes 8192)
# The state parser reads its models from seeds of the archive corpus.
target_compile_definitions(fuzz_state PRIVATE SENSE_FUZZ_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus/archive")
