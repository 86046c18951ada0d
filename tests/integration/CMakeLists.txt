# End-to-end tests of the sense-engine CLI (exit codes, messages, golden outputs).
add_executable(sense_cli_tests cli_test.cpp synthesis_cli_test.cpp simulation_cli_test.cpp export_cli_test.cpp
  progress_cli_test.cpp shard_cli_test.cpp automaton_cli_test.cpp)
target_link_libraries(sense_cli_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(sense_cli_tests PRIVATE
  SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
  SENSE_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden"
  SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
  SENSE_FIXTURE_PLUGIN_DIR="${SENSE_FIXTURE_PLUGIN_DIR}")
add_dependencies(sense_cli_tests sense-engine sense-plant-robot sense-plant-di sense-plant-jet sense-plant-dcdc
  sense-plant-vehicle
  fixture-wrong_abi fixture-no_factory fixture-foreign fixture-throwing_factory fixture-null_factory sense-rule-prolonged sense-rule-time_varying
  sense-spec-safety sense-spec-reach sense-spec-persistence sense-spec-recurrence sense-spec-generalized_recurrence
  sense-rule-information sense-backend-c)
# Label `cli`: these also run under the sanitizers (the asan preset), the other integration tests not.
# `cli_release` (release only): the CLI on large abstractions (DC-DC), 35-45 s each under ASan; the
# same commands run under ASan on small problems in the other tests.
set(SENSE_CLI_RELEASE_ONLY "CliShards.ShardsMergeIntoTheSingleRunsPlantFile:Cli.TheDisturbedDcDcConverterStaysSafe")
gtest_discover_tests(sense_cli_tests
  DISCOVERY_MODE PRE_TEST
  TEST_FILTER "-${SENSE_CLI_RELEASE_ONLY}"
  PROPERTIES LABELS cli TIMEOUT 300)
gtest_discover_tests(sense_cli_tests
  DISCOVERY_MODE PRE_TEST
  TEST_FILTER "${SENSE_CLI_RELEASE_ONLY}"
  PROPERTIES LABELS cli_release TIMEOUT 300)

# Tests that run the two-robots synthesis (about a minute each).
add_executable(sense_cli_long_tests simulation_long_test.cpp)
target_link_libraries(sense_cli_long_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(sense_cli_long_tests PRIVATE
  SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
  SENSE_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden"
  SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
add_dependencies(sense_cli_long_tests sense-engine sense-plant-tworobots sense-rule-prolonged
  sense-spec-generalized_recurrence sense-plant-dcdc sense-rule-information sense-spec-safety
  sense-plant-vehicle sense-spec-reach)
# Label `long` (not integration): `ctest -LE long` is the quick tier (issue 19, finding 11).
gtest_discover_tests(sense_cli_long_tests
  DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS long TIMEOUT 900)
# Code generation: compiles and simulates generated code (cc, c++, GHDL, Icarus).
add_executable(sense_codegen_tests codegen_test.cpp)
target_link_libraries(sense_codegen_tests PRIVATE sense::engine GTest::gtest_main)
target_compile_definitions(sense_codegen_tests PRIVATE
  SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
  SENSE_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden"
  SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
  SENSE_CODEGEN_DIR="${PROJECT_SOURCE_DIR}/tests/codegen")
add_dependencies(sense_codegen_tests sense-engine sense-plant-robot sense-rule-prolonged sense-spec-safety
  sense-spec-reach sense-spec-generalized_recurrence sense-backend-c sense-backend-cpp sense-backend-vhdl
  sense-backend-verilog sense-backend-c-lut)
# The HDL simulations (GHDL, Icarus) take 30-45 s alone and several times that on a loaded
# machine (one timed out at 300 s): their own label `long` and a generous limit (a test takes one label:
# GoogleTest's PROPERTIES splits a list).
gtest_discover_tests(sense_codegen_tests
  DISCOVERY_MODE PRE_TEST
  TEST_FILTER "-*Ghdl*:*Icarus*"
  PROPERTIES LABELS integration TIMEOUT 300)
gtest_discover_tests(sense_codegen_tests
  DISCOVERY_MODE PRE_TEST
  TEST_FILTER "*Ghdl*:*Icarus*"
  PROPERTIES LABELS long TIMEOUT 1200)

# The table-size stress tier: every stage on the smallest node table under --bdd-gc-stress and on
# a large one writes the same files (docs/architecture.md, "Raw node indices").
add_executable(sense_stress_tests table_size_test.cpp)
target_link_libraries(sense_stress_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(sense_stress_tests PRIVATE
  SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
  SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
  SENSE_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden"
  SENSE_CODEGEN_DIR="${PROJECT_SOURCE_DIR}/tests/codegen")
add_dependencies(sense_stress_tests sense-engine sense-plant-robot sense-rule-prolonged sense-rule-time_varying
  sense-spec-safety sense-spec-reach sense-spec-persistence sense-spec-recurrence sense-spec-generalized_recurrence
  sense-backend-c sense-backend-cpp sense-backend-vhdl sense-backend-verilog sense-backend-c-lut)
gtest_discover_tests(sense_stress_tests
  DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS stress TIMEOUT 900)

# Docs are claims: every command and source block of README.md and docs/ runs or compiles.
add_executable(sense_docs_tests docs_test.cpp)
target_link_libraries(sense_docs_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
target_compile_definitions(sense_docs_tests PRIVATE
  SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
  SENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SENSE_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(sense_docs_tests sense-engine sense-plant-robot sense-plant-dcdc sense-plant-di sense-plant-vehicle
  sense-rule-prolonged
  sense-rule-time_varying sense-spec-safety sense-spec-reach sense-spec-persistence sense-spec-recurrence
  sense-spec-generalized_recurrence sense-backend-c sense-backend-cpp sense-backend-vhdl sense-backend-verilog
  sense-backend-c-lut)
gtest_discover_tests(sense_docs_tests
  DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS integration TIMEOUT 600)
# docs/python.md imports the module from the installed tree.
if(TARGET sense_python)
  add_dependencies(sense_docs_tests sense_python sense-rule-information)
endif()
# docs/simulation.md runs sense-ns3.
if(TARGET sense-ns3)
  add_dependencies(sense_docs_tests sense-ns3 sense-rule-information)
endif()
# docs/octave.md runs the installed MEX functions.
if(TARGET sense_octave)
  add_dependencies(sense_docs_tests sense_octave)
endif()

# sense-ns3 (when ns-3 is installed): closed loops over ns-3 channels.
if(TARGET sense-ns3)
  add_executable(sense_ns3_tests ns3_test.cpp)
  target_link_libraries(sense_ns3_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(sense_ns3_tests PRIVATE
    SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
    SENSE_NS3_EXE="$<TARGET_FILE:sense-ns3>"
    SENSE_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden"
    SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  add_dependencies(sense_ns3_tests sense-engine sense-ns3 sense-plant-robot sense-rule-prolonged
    sense-rule-information sense-spec-generalized_recurrence)
  gtest_discover_tests(sense_ns3_tests
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS integration TIMEOUT 600)
endif()

# sense-engine-mpi: the abstraction over MPI ranks equals the single process's (when MPI is found).
if(TARGET sense-engine-mpi AND SENSE_MPIEXEC)
  add_executable(sense_mpi_tests mpi_test.cpp)
  target_link_libraries(sense_mpi_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(sense_mpi_tests PRIVATE
    SENSE_ENGINE_EXE="$<TARGET_FILE:sense-engine>"
    SENSE_MPI_EXE="$<TARGET_FILE:sense-engine-mpi>"
    SENSE_MPIEXEC="${SENSE_MPIEXEC}"
    SENSE_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden"
    SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  add_dependencies(sense_mpi_tests sense-engine sense-engine-mpi sense-plant-dcdc sense-plant-vehicle sense-plant-di)
  gtest_discover_tests(sense_mpi_tests
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS integration TIMEOUT 600)
endif()
# docs/cluster.md runs sense-engine-mpi.
if(TARGET sense-engine-mpi)
  add_dependencies(sense_docs_tests sense-engine-mpi)
endif()
