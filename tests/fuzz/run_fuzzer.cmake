# One short fuzz run (a CTest test of label `fuzz`): FUZZER for SECONDS on a
# fresh copy of CORPUS in WORK_DIR, inputs up to MAX_LEN bytes; a crash fails
# the test and leaves its reproducer in WORK_DIR/findings (docs/fuzzing.md).
#   cmake -DFUZZER=... -DCORPUS=... -DWORK_DIR=... -DMAX_LEN=... -DSECONDS=... -DSUPPRESSIONS=... -P run_fuzzer.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/corpus" "${WORK_DIR}/findings")
file(GLOB seeds "${CORPUS}/*")
file(COPY ${seeds} DESTINATION "${WORK_DIR}/corpus")
set(ENV{UBSAN_OPTIONS} "print_stacktrace=1:halt_on_error=1")
set(ENV{LSAN_OPTIONS} "suppressions=${SUPPRESSIONS}")
execute_process(
  COMMAND "${FUZZER}" -max_total_time=${SECONDS} -max_len=${MAX_LEN} -timeout=25 -print_final_stats=1
          "-artifact_prefix=${WORK_DIR}/findings/" "${WORK_DIR}/corpus"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
file(WRITE "${WORK_DIR}/fuzz.log" "${out}${err}")
string(REGEX MATCH "stat::number_of_executed_units: *[0-9]+" runs "${err}")
string(REGEX REPLACE ".*: *" "" runs "${runs}")
if(NOT rc EQUAL 0)
  file(GLOB findings "${WORK_DIR}/findings/*")
  # The report from its first line on (the progress lines before it say nothing).
  string(REGEX MATCH "(sense fuzz:|terminate called|runtime error|==[0-9]+==( |)ERROR).*" report "${err}")
  if(NOT report)
    set(report "${err}")
  endif()
  string(SUBSTRING "${report}" 0 20000 report)
  message(FATAL_ERROR "${FUZZER} failed (${rc}) after ${runs} inputs; reproducer: ${findings}\n${report}")
endif()
message(STATUS "${FUZZER}: ${runs} inputs in ${SECONDS} s, no crash (log: ${WORK_DIR}/fuzz.log)")
