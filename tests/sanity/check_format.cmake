# Every C++ file of the repository follows .clang-format (clang-format --dry-run -Werror).
#   cmake -DCLANG_FORMAT=... -DSOURCE_DIR=... -P check_format.cmake
foreach(top engine plugins apps ns3 mpi rules specs backends plants bench tests)
  file(GLOB_RECURSE found "${SOURCE_DIR}/${top}/*.cpp" "${SOURCE_DIR}/${top}/*.hpp" "${SOURCE_DIR}/${top}/*.h")
  list(APPEND files ${found})
endforeach()
list(FILTER files EXCLUDE REGEX "/tests/golden/")
execute_process(COMMAND "${CLANG_FORMAT}" --dry-run -Werror ${files} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "files that do not follow .clang-format (clang-format -i fixes them):\n${err}")
endif()
list(LENGTH files n)
message(STATUS "${n} files follow .clang-format")
