#!/usr/bin/env bash
# Quick start, main job: installs what is missing, builds in release mode and
# runs the robot example (for now: the robot arena's target set, written to a
# .sense file and dumped; later stages extend it to the whole pipeline).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh release

engine=build/release/bin/sense-engine
out=out/robot
mkdir -p "$out"
echo
echo "sense: robot example (64 x 64 arena, targets T1 and T2 of examples/README.md)"
set -x
"$engine" set --lb 0,0 --ub 63,63 --eta 1,1 --box 5:15,45:55 --box 45:55,5:15 --name targets -o "$out/targets.sense"
"$engine" dump "$out/targets.sense" --limit 5
{ set +x; } 2>/dev/null
echo
echo "sense: wrote $out/targets.sense"
