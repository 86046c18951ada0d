find_package(GTest REQUIRED)
find_package(fmt REQUIRED)
include(GoogleTest)
add_subdirectory(fixtures)
add_subdirectory(unit)
add_subdirectory(sanity)
# The sanitizer build runs the unit tests only (scripts/run-tests.sh): it need not build the rest.
if(SENSE_BUILD_CLI_TESTS)
  add_subdirectory(integration)

  # The out-of-tree plugin build against the installed SDK.
  add_test(NAME plugin.out_of_tree_build
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -DWORK_DIR=${CMAKE_BINARY_DIR}/tests/out-of-tree -P ${PROJECT_SOURCE_DIR}/tests/plugin/run.cmake)
  set_tests_properties(plugin.out_of_tree_build PROPERTIES LABELS plugin TIMEOUT 300)
endif()

# The Python module's tests (pytest, Debian's python3-pytest), when the module is built.
if(SENSE_BUILD_CLI_TESTS AND TARGET sense_python)
  add_test(NAME python.pytest
    COMMAND ${SENSE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python.pytest PROPERTIES LABELS integration TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${SENSE_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;SENSE_TEST_ENGINE=$<TARGET_FILE:sense-engine>;MPLBACKEND=Agg")
endif()

# The Octave interface's tests (octave-cli), when the MEX functions are built.
if(SENSE_BUILD_CLI_TESTS AND TARGET sense_octave)
  add_test(NAME octave.mex
    COMMAND ${SENSE_OCTAVE_CLI} --no-history --norc --quiet --no-gui --eval
            "addpath('${SENSE_OCTAVE_DIR}'); sense_work = '${CMAKE_BINARY_DIR}/tests/octave-work'; sense_source = '${PROJECT_SOURCE_DIR}'; sense_engine = '$<TARGET_FILE:sense-engine>'; run('${PROJECT_SOURCE_DIR}/tests/octave/run_tests.m')")
  set_tests_properties(octave.mex PROPERTIES LABELS integration TIMEOUT 900
    ENVIRONMENT "PATH=$<TARGET_FILE_DIR:sense-engine>:/usr/bin:/bin"
    ENVIRONMENT_MODIFICATION "SENSE_PLUGIN_PATH=unset:;SENSE_MEMORY_LIMIT=unset:")
endif()
