# The sanity tier (label `sanity`): rules of the sources that no compiler checks.
add_executable(sense_sanity_tests source_rules_test.cpp)
target_link_libraries(sense_sanity_tests PRIVATE GTest::gtest_main)
target_compile_definitions(sense_sanity_tests PRIVATE SENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(sense_sanity_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS sanity TIMEOUT 120)

# Every public header compiles on its own (its includes are its own), and twice
# (include guards). One translation unit per header, part of the normal build:
# compiled in parallel with the rest and only again when a header changes.
file(GLOB sense_public_headers RELATIVE "${PROJECT_SOURCE_DIR}/engine/include"
     CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/engine/include/sense/*.hpp")
file(GLOB sense_sdk_headers RELATIVE "${PROJECT_SOURCE_DIR}/plugins/include"
     CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/plugins/include/sense/plugin/*.hpp")
set(header_units "")
foreach(header IN LISTS sense_public_headers sense_sdk_headers)
  string(MAKE_C_IDENTIFIER "${header}" id)
  set(unit "${CMAKE_CURRENT_BINARY_DIR}/headers/${id}.cpp")
  file(CONFIGURE OUTPUT "${unit}" CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND header_units "${unit}")
endforeach()
add_library(sense_headers_compile_alone OBJECT ${header_units})
# The engine's usage requirements (include paths, definitions) and nothing else.
target_link_libraries(sense_headers_compile_alone PRIVATE sense_engine)
target_compile_options(sense_headers_compile_alone PRIVATE -O0 -Wall -Wextra -Werror)

# The code follows .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME sanity.clang_format
    COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${CLANG_FORMAT} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_format.cmake)
  set_tests_properties(sanity.clang_format PROPERTIES LABELS sanity TIMEOUT 300)
else()
  message(WARNING "clang-format not found: the test sanity.clang_format is not defined (scripts/install-deps.sh installs it)")
endif()
