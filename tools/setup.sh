#!/usr/bin/env bash
# quadsim set-up: install what is missing (Debian packages only), build in Release, then
#   tools/setup.sh run    run the main job: the default Monte-Carlo study (configs/montecarlo_default.json);
#                         builds only the quadsim binary
#   tools/setup.sh test   run the whole test suite through ctest; builds everything
#   tools/setup.sh build  only install and build everything (binary, tests, benchmarks), run nothing
#   tools/setup.sh --print-packages MODE   print the Debian packages MODE installs, one a line, and exit
# Each mode installs only what it needs, with apt-get --no-install-recommends, each adding to the one before:
#   run:   g++ gcc make cmake xz-utils libeigen3-dev libcli11-dev nlohmann-json3-dev libboost-math-dev libnlopt-cxx-dev
#   build: + catch2
#   test:  + parallel python3 python3-numpy python3-matplotlib git python3-dev pybind11-dev python3-pytest python3-distributed
# (run's: the binary's build dependencies and what tools/build_sundials.sh needs; build's: Catch2 for the
# test suite; test's: what the tests run: GNU parallel, /usr/bin/python3 with numpy and matplotlib, git, the
# Python module's build (python3-dev, pybind11-dev), pytest, and Dask (python3-distributed) for its driver.)
# SUNDIALS is built from Debian's source package (tools/build_sundials.sh; `apt-get source` needs a
# deb-src entry, which that script adds, and apt only, not dpkg-dev). Debian's libsundials-dev, which
# pulls PETSc, Trilinos and MPI (about 320 MB), is installed only when that build fails or is switched off.
# Each step's time (apt, SUNDIALS, cmake configure, build, the run or the tests) goes to stderr, one line
# each. Usage errors exit 2, before anything is installed or built.
# Environment: BUILD_DIR (default build), JOBS (default nproc), QUADSIM_SKIP_APT=1 to skip installs,
#   QUADSIM_SUNDIALS_SOURCE=0 to use Debian's libsundials-dev instead of the source build.
set -euo pipefail

usage() { echo "usage: tools/setup.sh [build|run|test] | --print-packages build|run|test" >&2; exit 2; }

# The packages of each mode (documented above; tests/tools/test_setup_script.py checks both agree).
sundials_source_packages=(gcc make cmake xz-utils)   # tools/build_sundials.sh: C compiler, cmake, .tar.xz
binary_packages=(g++ make cmake libeigen3-dev libcli11-dev nlohmann-json3-dev libboost-math-dev libnlopt-cxx-dev)
test_build_packages=(catch2)
test_run_packages=(parallel python3 python3-numpy python3-matplotlib git python3-dev pybind11-dev python3-pytest
                   python3-distributed)
sundials_fallback_packages=(libsundials-dev)

# mode_packages MODE: the packages MODE installs, one a line, without repeats.
mode_packages() {
  local list=()
  case "$1" in
    run) list=("${binary_packages[@]}" "${sundials_source_packages[@]}") ;;
    build) list=("${binary_packages[@]}" "${sundials_source_packages[@]}" "${test_build_packages[@]}") ;;
    test) list=("${binary_packages[@]}" "${sundials_source_packages[@]}" "${test_build_packages[@]}"
                "${test_run_packages[@]}") ;;
    *) return 1 ;;
  esac
  printf '%s\n' "${list[@]}" | awk '!seen[$0]++'
}

if [ "${1:-}" = "--print-packages" ]; then
  [ $# -eq 2 ] || usage
  mode_packages "$2" || usage
  exit 0
fi
[ $# -le 1 ] || usage
mode="${1:-build}"
case "$mode" in
  build | run | test) ;;
  -h | --help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
  *) usage ;;
esac

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc 2>/dev/null || echo 2)}"

# Step timing: step_begin, then step_end "what" prints "setup: what took N s" on stderr.
now() { date +%s.%N; }
step_t0=""
setup_t0="$(now)"
step_begin() { step_t0="$(now)"; }
step_end() { echo "setup: $1 took $(LC_ALL=C awk -v a="$step_t0" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }') s" >&2; }

# install_missing PACKAGE...: apt-get install those not installed yet (nothing with QUADSIM_SKIP_APT=1).
install_missing() {
  [ "${QUADSIM_SKIP_APT:-0}" = "1" ] && return 0
  local missing=() p
  for p in "$@"; do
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
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

# sundials_cmake_args: sets the array sundials_args. Optimised SUNDIALS (docs/performance.md): the same
# 6.4.1 source as Debian's package, built at -O3 in the build tree (CVODE ~3x faster, bit-identical
# results; Debian's binaries are unoptimised). If that build fails (or QUADSIM_SUNDIALS_SOURCE=0),
# Debian's libsundials-dev is installed and used.
sundials_cmake_args() {
  local dir
  sundials_args=(-USUNDIALS_DIR)
  sundials_step="SUNDIALS source build (tools/build_sundials.sh)"
  if [ "${QUADSIM_SUNDIALS_SOURCE:-1}" = "1" ] &&
     dir="$(JOBS="$jobs" tools/build_sundials.sh "$build_dir/_deps/sundials-install")"; then
    sundials_args=(-DSUNDIALS_DIR="$dir")
    return 0
  fi
  echo "setup: SUNDIALS source build skipped or failed, using Debian's libsundials-dev (CVODE ~3x slower)" >&2
  sundials_step="SUNDIALS: source build skipped or failed, and the fallback's libsundials-dev"
  install_missing "${sundials_fallback_packages[@]}"
}

# cmake_option_args: -D options of the mode. run builds only the binary and needs no Catch2, so a new
# build tree gets no tests or benchmarks; one configured with them (by build or test) keeps them.
cmake_option_args() {
  option_args=(-DQUADSIM_BUILD_TESTS=ON -DQUADSIM_BUILD_BENCH=ON)
  [ "$mode" = "run" ] || return 0
  option_args=()
  local opt
  for opt in QUADSIM_BUILD_TESTS QUADSIM_BUILD_BENCH; do
    grep -qs "^$opt:BOOL=ON$" "$build_dir/CMakeCache.txt" || option_args+=("-D$opt=OFF")
  done
}

step_begin
mapfile -t packages < <(mode_packages "$mode")
install_missing "${packages[@]}"
step_end "apt (${#packages[@]} packages for $mode)"

step_begin
sundials_cmake_args
step_end "$sundials_step"

step_begin
cmake_option_args
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "${sundials_args[@]}" ${option_args[@]+"${option_args[@]}"}
step_end "cmake configure"

step_begin
targets=()
[ "$mode" = "run" ] && targets=(--target quadsim)
cmake --build "$build_dir" -j "$jobs" ${targets[@]+"${targets[@]}"}
step_end "build (${targets[1]:-all targets})"

rc=0
case "$mode" in
  build) ;;
  run)
    step_begin
    mkdir -p out
    "$build_dir/quadsim" montecarlo --config configs/montecarlo_default.json --output out/montecarlo.json || rc=$?
    step_end "run (quadsim montecarlo)"
    ;;
  test)
    step_begin
    (cd "$build_dir" && ctest --output-on-failure -j "$jobs") || rc=$?
    step_end "test (ctest)"
    ;;
esac
step_t0="$setup_t0"
step_end "all steps of $mode"
exit $rc
