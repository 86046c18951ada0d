#!/usr/bin/env bash
# Installs the Debian 12 packages sense needs, and only those that are missing.
# Idempotent; needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config
  libbdd-dev                        # BuDDy 2.4
  libboost-dev libboost-program-options-dev libboost-graph-dev
  libeigen3-dev libtomlplusplus-dev nlohmann-json3-dev libfmt-dev libmuparser-dev
  zlib1g-dev                        # plant files compress their successor boxes
  libgtest-dev libgmock-dev libbenchmark-dev
  ghdl iverilog                     # the codegen tests simulate generated VHDL and Verilog
  yosys                             # optional for tests; bench/codegen counts cells with it
  clang-format                      # the sanity tier checks the code against .clang-format
  clang libclang-rt-14-dev          # the fuzz preset: libFuzzer and the sanitizers' runtimes (docs/fuzzing.md)
  pybind11-dev python3-dev python3-numpy python3-matplotlib python3-pytest  # the Python module (docs/python.md)
  octave-dev                        # the Octave interface: mkoctfile and octave-cli (docs/octave.md)
  libns3-dev                        # sense-ns3: closed loops over simulated networks (docs/simulation.md)
  libopenmpi-dev openmpi-bin        # sense-engine-mpi: the abstraction over MPI ranks (docs/cluster.md)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "sense: all ${#packages[@]} build dependencies are installed"
  exit 0
fi

echo "sense: installing ${missing[*]}"
as_root=()
if [[ $(id -u) -ne 0 ]]; then
  if command -v sudo >/dev/null; then as_root=(sudo); else
    echo "sense: these packages are missing and I am not root: ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
