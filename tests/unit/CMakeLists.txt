add_executable(sense_unit_tests
  main.cpp
  archive_test.cpp
  context_test.cpp
  explicit_test.cpp
  grid_test.cpp
  layout_test.cpp
  set_test.cpp
)
# Engine internals (detail/) are tested directly too.
target_include_directories(sense_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(sense_unit_tests PRIVATE sense::engine GTest::gtest fmt::fmt)
set(sanitizer_environment "")
if(SENSE_SANITIZE)
  set(sanitizer_environment ENVIRONMENT
    "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()
gtest_discover_tests(sense_unit_tests
  DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS unit TIMEOUT 120 ${sanitizer_environment})
