#!/usr/bin/env bash
# quadsim set-up: install what is missing (Debian packages only), build in Release, then
#   tools/setup.sh run    run the main job: the default Monte-Carlo study (configs/montecarlo_default.json)
#   tools/setup.sh test   run the whole test suite through ctest
#   tools/setup.sh build  only install and build
# Environment: BUILD_DIR (default build), JOBS (default nproc), QUADSIM_SKIP_APT=1 to skip installs.
set -euo pipefail

mode="${1:-build}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc 2>/dev/null || echo 2)}"

packages=(g++ make cmake pkg-config xz-utils libeigen3-dev libsundials-dev libcli11-dev nlohmann-json3-dev catch2 parallel libboost-math-dev libnlopt-cxx-dev
          python3 python3-numpy python3-matplotlib)

install_missing() {
  [ "${QUADSIM_SKIP_APT:-0}" = "1" ] && return 0
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${missing[*]}" >&2
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install ${missing[*]}" >&2; exit 1; }
    sudo="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q "${missing[@]}"
}

build() {
  # Optimised SUNDIALS (issue 7): the same 6.4.1 source as Debian's package, built at -O3 in the build
  # tree (CVODE ~3x faster, bit-identical results; Debian's binaries are unoptimised). Falls back to
  # Debian's libsundials-dev if the source build fails. QUADSIM_SUNDIALS_SOURCE=0 skips it.
  local sundials_args=(-USUNDIALS_DIR) sundials_dir
  if [ "${QUADSIM_SUNDIALS_SOURCE:-1}" = "1" ] &&
     sundials_dir="$(JOBS="$jobs" tools/build_sundials.sh "$build_dir/_deps/sundials-install")"; then
    sundials_args=(-DSUNDIALS_DIR="$sundials_dir")
  else
    echo "setup: SUNDIALS source build skipped or failed, using Debian's libsundials (CVODE ~3x slower)" >&2
  fi
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "${sundials_args[@]}"
  cmake --build "$build_dir" -j "$jobs"
}

install_missing
build

case "$mode" in
  build) ;;
  run)
    mkdir -p out
    "$build_dir/quadsim" montecarlo --config configs/montecarlo_default.json --output out/montecarlo.json
    ;;
  test)
    cd "$build_dir"
    ctest --output-on-failure -j "$jobs"
    ;;
  *) echo "usage: tools/setup.sh [build|run|test]" >&2; exit 2 ;;
esac
