#!/usr/bin/env bash
# Runs quadsim_bench from one or more build trees and writes the tables into docs/performance.md.
#
#   tools/bench.sh [BUILD_DIR ...]        default: build (and build-opt if it exists)
#   e.g. build = Debian's libsundials, build-opt = configured with
#        -DSUNDIALS_DIR=build/_deps/sundials-install/lib/cmake/sundials (tools/build_sundials.sh)
#
# Environment: BENCH_ARGS (extra quadsim_bench options, e.g. "--repeats 11 --mc-flights 400"),
# BENCH_DOC (default docs/performance.md). The JSON of each run is kept as BUILD_DIR/bench.json.
# Runs are sequential (never two benchmarks at once: they would share the cores they measure).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
dirs=("$@")
if [ ${#dirs[@]} -eq 0 ]; then
  dirs=(build)
  [ -d build-opt ] && dirs+=(build-opt)
fi
jsons=()
for d in "${dirs[@]}"; do
  exe="$d/bench/quadsim_bench"
  [ -x "$exe" ] || { echo "bench.sh: $exe not built (cmake --build $d --target quadsim_bench)" >&2; exit 1; }
  echo "bench.sh: running $exe ${BENCH_ARGS:-}" >&2
  # shellcheck disable=SC2086
  "$exe" ${BENCH_ARGS:-} >"$d/bench.json"
  jsons+=("$d/bench.json")
done
doc="${BENCH_DOC:-docs/performance.md}"
mkdir -p "$(dirname "$doc")"
python3 tools/bench_table.py "${jsons[@]}" --write "$doc" --command "tools/bench.sh ${dirs[*]}${BENCH_ARGS:+ (BENCH_ARGS=$BENCH_ARGS)}"
echo "bench.sh: wrote $doc" >&2
