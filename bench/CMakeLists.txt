# Benchmarks (Google Benchmark). Not part of the test suite: timing never
# decides a test. Run: build/release/bin/sense_bench (see bench/README.md).
add_executable(sense_bench engine_bench.cpp)
target_include_directories(sense_bench PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(sense_bench PRIVATE sense::engine benchmark::benchmark)

find_package(fmt REQUIRED)
add_executable(sense_bench_abstraction abstraction_bench.cpp)
target_link_libraries(sense_bench_abstraction PRIVATE sense::engine fmt::fmt Boost::program_options)

add_executable(sense_bench_table1 table1_bench.cpp)
target_link_libraries(sense_bench_table1 PRIVATE sense::engine fmt::fmt Boost::program_options)

add_executable(sense_bench_synthesis synthesis_bench.cpp)
target_link_libraries(sense_bench_synthesis PRIVATE sense::engine fmt::fmt Boost::program_options)

add_executable(sense_bench_codegen codegen_bench.cpp)
target_link_libraries(sense_bench_codegen PRIVATE sense::engine fmt::fmt Boost::program_options)

# Every case-study bench answers --help without running a case, and refuses an unknown option
# (exit 2) before any: nothing is written into the folder it runs in.
foreach(bench sense_bench_abstraction sense_bench_table1 sense_bench_synthesis sense_bench_codegen)
  add_test(NAME bench.${bench}.help
    COMMAND sh -c [=[d=$(mktemp -d) && cd "$d" && "$0" --help | grep -q '^Usage: ' && { "$0" --no-such-option 2>/dev/null; test $? -eq 2; } && test -z "$(ls -A)"; rc=$?; cd / && rm -rf "$d"; exit $rc]=]
            $<TARGET_FILE:${bench}>)
  set_tests_properties(bench.${bench}.help PROPERTIES LABELS integration TIMEOUT 120)
endforeach()
