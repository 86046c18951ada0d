#!/usr/bin/env bash
# Quick start, tests: installs what is missing, builds in release mode and runs
# the whole suite, then the unit and CLI tests again under ASan and UBSan (clang) and a
# short fuzz run of every reader.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh release
echo "sense: running the test suite (release)"
ctest --preset release

if [[ ${SENSE_SKIP_ASAN:-0} != 1 ]]; then
  # clang with ASan, UBSan and libFuzzer's coverage: the unit tests, the CLI tests (sense-engine
  # itself sanitized) and a short fuzz run of every reader (docs/fuzzing.md).
  ./scripts/build.sh asan
  echo "sense: unit and CLI tests under AddressSanitizer and UndefinedBehaviorSanitizer, 10 s of fuzzing per reader"
  ctest --preset asan
fi
