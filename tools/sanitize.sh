#!/usr/bin/env bash
# Sanitizer builds of quadsim (issue 8), each in its own build directory, then the tests:
#   tools/sanitize.sh            ASan + UBSan (build-asan), the whole ctest suite
#   tools/sanitize.sh thread     TSan (build-tsan), the Monte-Carlo / thread-pool tests (ctest -L montecarlo;
#                                only those are built)
# Any sanitizer report fails the run (UBSan halts on the first error, ASan/TSan exit non-zero).
# Extra arguments after the mode go to ctest (e.g. tools/sanitize.sh address -R io).
# Environment: BUILD_DIR (overrides the directory), JOBS (build and ctest parallelism, default 1).
set -euo pipefail

mode="${1:-address}"
[ $# -gt 0 ] && shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
jobs="${JOBS:-1}"

case "$mode" in
  address | asan)
    build_dir="${BUILD_DIR:-build-asan}"
    sanitize="address,undefined"
    ctest_args=()
    targets=(--target all)
    ;;
  thread | tsan)
    build_dir="${BUILD_DIR:-build-tsan}"
    sanitize="thread"
    ctest_args=(-L montecarlo)
    targets=(--target quadsim test_montecarlo)  # only what ctest -L montecarlo runs
    ;;
  *)
    echo "usage: tools/sanitize.sh [address|thread] [ctest args...]" >&2
    exit 2
    ;;
esac

# SUNDIALS: tools/setup.sh's optimised source build when it is there, else Debian's libsundials-dev.
sundials=()
[ -f build/_deps/sundials-install/lib/cmake/sundials/SUNDIALSConfig.cmake ] &&
  sundials=(-DSUNDIALS_DIR="$here/build/_deps/sundials-install/lib/cmake/sundials")
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUADSIM_SANITIZE="$sanitize" \
  -DQUADSIM_BUILD_BENCH=OFF "${sundials[@]}" >/dev/null
cmake --build "$build_dir" -j "$jobs" "${targets[@]}"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}"
echo "sanitize: $sanitize tests in $build_dir" >&2
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "${ctest_args[@]}" "$@"
