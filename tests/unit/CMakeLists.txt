add_executable(sense_unit_tests
  main.cpp
  abstraction_test.cpp
  archive_test.cpp
  context_test.cpp
  explicit_test.cpp
  graph_export_test.cpp
  game_test.cpp
  grid_test.cpp
  hoa_test.cpp
  layout_test.cpp
  ltl_test.cpp
  node_fold_test.cpp
  ncs_test.cpp
  plant_boxes_test.cpp
  plant_shards_test.cpp
  passive_axes_test.cpp
  plugin_registry_test.cpp
  problem_test.cpp
  set_test.cpp
  synthesis_test.cpp
  truth_table_test.cpp
  explicit_oracle.hpp
  information_test.cpp
  remote_tracking_test.cpp
  disturbance_test.cpp
  random_plants.hpp
  simulation_test.cpp
  actuator_test.cpp
)
# Engine internals (detail/) are tested directly too.
target_include_directories(sense_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(sense_unit_tests PRIVATE sense::engine GTest::gtest fmt::fmt)
target_compile_definitions(sense_unit_tests PRIVATE
  SENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SENSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
  SENSE_FIXTURE_PLUGIN_DIR="${SENSE_FIXTURE_PLUGIN_DIR}")
# The tests load the built-in plugins and the broken fixtures.
add_dependencies(sense_unit_tests sense-plant-di sense-plant-robot sense-plant-tworobots sense-plant-jet
  sense-plant-dcdc sense-plant-vehicle sense-plant-inver sense-plant-aircraft fixture-wrong_abi fixture-no_factory fixture-foreign fixture-throwing_factory fixture-null_factory
  sense-rule-prolonged sense-rule-time_varying sense-rule-information)
# The sanitizers' options (LSAN_OPTIONS, UBSAN_OPTIONS) come from the asan test preset: a list
# given through gtest_discover_tests' PROPERTIES would be split.
# Label `unit` runs under the sanitizers too; `unit_release` (release only) holds the byte-for-byte
# runs of large abstractions (DC-DC's 640,800 states, the vehicle), 40 s each under ASan: their
# code paths (slabs, shards, merging) run under ASan on the small problems of the other tests.
set(SENSE_UNIT_RELEASE_ONLY "Shards.SlabsChangeNothing:Shards.MergedShardsAreTheSingleRunByteForByte")
gtest_discover_tests(sense_unit_tests
  DISCOVERY_MODE PRE_TEST
  TEST_FILTER "-${SENSE_UNIT_RELEASE_ONLY}"
  PROPERTIES LABELS unit TIMEOUT 120)
gtest_discover_tests(sense_unit_tests
  DISCOVERY_MODE PRE_TEST
  TEST_FILTER "${SENSE_UNIT_RELEASE_ONLY}"
  PROPERTIES LABELS unit_release TIMEOUT 300)
