#!/usr/bin/env bash
# Builds the asan preset (clang, ASan + UBSan, libFuzzer) and runs every fuzz
# target of tests/fuzz for SECONDS each (default 600) on a copy of its seed
# corpus; fails if any target crashes (docs/fuzzing.md):
#   scripts/fuzz.sh [SECONDS_PER_TARGET]
# FUZZ_TARGETS="fuzz_state fuzz_boxes" runs only those. Crashes are kept in
# build/asan/findings/<target>/; the corpora grown in a run are thrown away.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
if ! [[ $seconds =~ ^[0-9]+$ ]] || ((seconds == 0)); then
  echo "usage: scripts/fuzz.sh [SECONDS_PER_TARGET]" >&2
  exit 2
fi

# target, seed corpus (tests/fuzz/corpus/...), -max_len (as in tests/fuzz/CMakeLists.txt)
all_targets=(
  "fuzz_archive archive 16384"
  "fuzz_archive_sealed archive 16384"
  "fuzz_problem problem 4096"
  "fuzz_state state 256"
  "fuzz_boxes boxes 8192"
)

./scripts/build.sh asan --target sense_fuzz_targets >/dev/null
bin=build/asan/bin
findings=build/asan/findings
work=$(mktemp -d "${TMPDIR:-/tmp}/sense-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT

export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp

# BuDDy never frees variables and cannot be restarted in a process
# (tests/fuzz/fuzz_support.hpp): each target runs in processes of at most
# FUZZ_CHUNK_SECONDS (60) on the corpus the previous ones grew.
chunk=${FUZZ_CHUNK_SECONDS:-60}
failed=0
for entry in "${all_targets[@]}"; do
  read -r target corpus max_len <<<"$entry"
  if [[ -n ${FUZZ_TARGETS:-} && " $FUZZ_TARGETS " != *" $target "* ]]; then continue; fi
  mkdir -p "$work/$target/corpus" "$findings/$target"
  cp tests/fuzz/corpus/"$corpus"/* "$work/$target/corpus/"
  log=$work/$target/fuzz.log
  rc=0 runs=0 left=$seconds start=$SECONDS
  while ((left > 0 && rc == 0)); do
    time=$((left < chunk ? left : chunk))
    "$bin/$target" -max_total_time="$time" -max_len="$max_len" -timeout=25 -print_final_stats=1 \
      -artifact_prefix="$findings/$target/" "$work/$target/corpus" >"$log" 2>&1 || rc=$?
    done_now=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    runs=$((runs + ${done_now:-0}))
    left=$((left - time))
  done
  elapsed=$((SECONDS - start))
  speed=$((runs / (elapsed > 0 ? elapsed : 1)))
  entries=$(find "$work/$target/corpus" -type f | wc -l)
  if ((rc == 0)); then
    printf 'sense fuzz: %-20s ok     %10d inputs in %4d s, %6d/s, corpus %d files\n' "$target" "$runs" "$elapsed" \
      "$speed" "$entries"
  else
    failed=1
    artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -n 1)
    cp "$log" "$findings/$target/fuzz.log"
    printf 'sense fuzz: %-20s FAILED (exit %d) after %d inputs; reproducer %s, log %s\n' "$target" "$rc" "$runs" \
      "${artifact:-none}" "$findings/$target/fuzz.log"
    grep -m 1 -E 'ERROR: |runtime error|sense fuzz:|terminate called|deadly signal' "$log" | sed 's/^/    /' || true
  fi
done
exit "$failed"
