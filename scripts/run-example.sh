#!/usr/bin/env bash
# Quick start, main job: installs what is missing, builds in release mode and
# runs the robot example (examples/robot.toml) through the stages that exist:
# today the plant abstraction and the NCS expansion (delays (2,2)).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh release

engine=build/release/bin/sense-engine
out=out/robot
mkdir -p "$out"
echo
echo "sense: robot example (64 x 64 arena, nine obstacles, targets T1 and T2; examples/robot.toml)"
set -x
"$engine" abstract examples/robot.toml -o "$out/plant.sense"
"$engine" expand "$out/plant.sense" --rule prolonged --delays 2,2 --initial-input 1,1 --initial-state 10,10 \
  -o "$out/ncs.sense"
"$engine" dump "$out/ncs.sense" --limit 2
{ set +x; } 2>/dev/null
echo
echo "sense: wrote $out/plant.sense and $out/ncs.sense"
