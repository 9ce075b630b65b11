#!/usr/bin/env bash
# Scale-out recipes of docs/scale_out.md, run as written on a small study:
#   scale_out.sh parallel QUADSIM SOURCE_DIR   the GNU parallel recipe with 4 shards, merged with the
#                                              page's merge command, equals a single run's report
#   scale_out.sh slurm QUADSIM SOURCE_DIR      tools/slurm_montecarlo.sh: bash -n, #SBATCH placement,
#                                              the exact arguments it passes (recorded by a stub) and its
#                                              refusals (MC_SHARDS for a re-run of some tasks too); its
#                                              4 array tasks with the real binary, merged,
#                                              equal a single run's report
# The reports are compared as tests/montecarlo/test_batch.cpp does: everything but `timing`,
# `provenance` and the replay commands (which name the report's own file) must be equal.
# Exit 0 when all checks pass, 1 with a FAIL line naming the check otherwise.
set -euo pipefail

[ $# -eq 3 ] || { echo "usage: $0 parallel|slurm QUADSIM SOURCE_DIR" >&2; exit 2; }
mode="$1"
bin="$(realpath -m -- "$2")"   # the recipes run in their own directories
src="$(realpath -m -- "$3")"
n=40       # runs of the small study (the default config, as in docs/scale_out.md)
m=4        # shards
python=/usr/bin/python3

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
[ -x "$bin" ] || fail "no quadsim binary at $bin"
[ -x "$python" ] || fail "$python is missing (tools/setup.sh installs python3)"

work="$(mktemp -d /tmp/quadsim_scale_out_XXXXXX)"
trap 'rm -rf "$work"' EXIT

# The report checks (same, shard, merged) are tests/cli/report_check.py's.
check() { "$python" "$src/tests/cli/report_check.py" "$@" || fail "${FUNCNAME[1]}: check $1 failed (above)"; }

# The single run both recipes must reproduce: $work/single/single.json.
single_run() {
  mkdir -p "$work/single"
  (cd "$work/single" && "$bin" montecarlo -q -n "$n" -o single.json) ||
    fail "single run: quadsim montecarlo -q -n $n -o single.json exited $?"
}

# The GNU parallel recipe of docs/scale_out.md for N runs in M shards with binary Q (the page shows
# N=100000, M=8, Q=build/quadsim). Line 1 flies the shards, line 2 merges them.
parallel_recipe() {
  printf '%s\n' "parallel -j $2 $3 montecarlo -q -n $1 --shard {}/$2 -o shard{}.json ::: \$(seq 1 $2)" \
                "$3 merge shard*.json -o all.json"
}

test_parallel() {
  local readme="$src/docs/scale_out.md" line qbin rc
  # The recipe tested here is the page's, character for character.
  while IFS= read -r line; do
    grep -qxF -- "$line" "$readme" || fail "docs/scale_out.md no longer shows the recipe this test runs: $line"
  done < <(parallel_recipe 100000 8 build/quadsim)

  command -v parallel >/dev/null ||
    fail "GNU parallel is not installed; tools/setup.sh installs it (Debian package \`parallel\`)"
  parallel --version 2>/dev/null | grep -q "GNU parallel" ||
    fail "\`parallel\` ($(command -v parallel)) is not GNU parallel (moreutils' parallel?); install Debian's \`parallel\`"

  printf -v qbin '%q' "$bin"
  mkdir -p "$work/parallel"
  local -a recipe
  mapfile -t recipe < <(parallel_recipe "$n" "$m" "$qbin")
  echo "running in $work/parallel:" >&2
  printf '  %s\n' "${recipe[@]}" >&2
  (cd "$work/parallel" && bash -c "${recipe[0]}") || fail "the parallel line exited $? (a shard failed)"
  local k
  for k in $(seq 1 "$m"); do
    [ -f "$work/parallel/shard$k.json" ] || fail "parallel wrote no shard$k.json"
    check shard "$work/parallel/shard$k.json" "$k" "$m" "$n"
  done
  rc=0
  (cd "$work/parallel" && bash -c "${recipe[1]}") || rc=$?
  [ "$rc" -eq 0 ] || fail "the merge line exited $rc (1: a shard is missing, 2: the reports do not belong together)"
  check merged "$work/parallel/all.json" "$n"
  single_run
  check same "$work/single/single.json" "$work/parallel/all.json"
  echo "ok: $m shards by GNU parallel, merged, equal the single run of $n" >&2
}

test_slurm() {
  local script="$src/tools/slurm_montecarlo.sh" rc
  [ -f "$script" ] || fail "no $script"
  bash -n "$script" || fail "bash -n $script: syntax error"
  # sbatch reads #SBATCH directives only before the first command.
  local first late
  first="$(awk '!/^[[:space:]]*(#|$)/ { print NR; exit }' "$script")"
  late="$(awk -v f="$first" 'NR > f && /^#SBATCH/ { print NR ": " $0 }' "$script")"
  [ -z "$late" ] || fail "#SBATCH after the first command (line $first), sbatch ignores: $late"
  grep -q '^#SBATCH --cpus-per-task=' "$script" || fail "$script sets no #SBATCH --cpus-per-task"
  grep -qF 'tools/slurm_montecarlo.sh' "$src/docs/scale_out.md" || fail "docs/scale_out.md does not point to tools/slurm_montecarlo.sh"
  local merge_line='build/quadsim merge shard_*.json -o all.json'
  grep -qF -- "#   $merge_line" "$script" || fail "$script no longer documents the merge step: $merge_line"

  # A stub quadsim records its arguments, one a line.
  mkdir -p "$work/stub/build" "$work/out"
  cat >"$work/stub/build/quadsim" <<'EOF'
#!/bin/bash
printf '%s\n' "$@" >"$STUB_LOG"
EOF
  chmod +x "$work/stub/build/quadsim"
  # Runs the script as array task $1 of $2 in the directory $work/stub, in a clean environment
  # plus the given VAR=VALUE; the stub's record is $work/argv.
  task() {
    local id="$1" count="$2"
    shift 2
    rm -f "$work/argv"
    # shellcheck disable=SC2086  # EXTRA_ARGS is split on purpose
    (cd "$work/stub" && env -i PATH="/usr/bin:/bin" HOME="$work" STUB_LOG="$work/argv" \
      SLURM_ARRAY_TASK_ID="$id" SLURM_ARRAY_TASK_COUNT="$count" "$@" bash "$script" ${EXTRA_ARGS:-})
  }
  expect_argv() {
    local want
    want="$(printf '%s\n' "$@")"
    [ -f "$work/argv" ] || fail "$what: quadsim was not called"
    [ "$(cat "$work/argv")" = "$want" ] ||
      fail "$what: quadsim got [$(tr '\n' ' ' <"$work/argv")], expected [$(tr '\n' ' ' <<<"$want")]"
  }

  what="task 2 of 4, N, CPUs and output directory set"
  task 2 4 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=4 SLURM_CPUS_PER_TASK=3 \
    QUADSIM="$work/stub/build/quadsim" MC_N=40 MC_OUT="$work/out" || fail "$what: exited $?"
  expect_argv montecarlo -q -n 40 -j 3 --shard 2/4 -o "$work/out/shard_2.json"

  what="task 2 of 4, defaults (build/quadsim of the submit directory, 1000000 runs, 1 thread, ./)"
  task 2 4 || fail "$what: exited $?"
  expect_argv montecarlo -q -n 1000000 -j 1 --shard 2/4 -o ./shard_2.json

  what="task 4 of 4 with config, seed and extra options"
  EXTRA_ARGS="--set controller.k_q=2" task 4 4 MC_CONFIG=cfg.json MC_SEED=7 MC_N=40 ||
    fail "$what: exited $?"
  expect_argv montecarlo -q -n 40 -j 1 --config cfg.json --seed 7 --shard 4/4 -o ./shard_4.json \
    --set controller.k_q=2

  what="a lost task re-run alone: --array=3 (Slurm: task 3 of 1, 3-3) with MC_SHARDS=4"
  task 3 1 SLURM_ARRAY_TASK_MIN=3 SLURM_ARRAY_TASK_MAX=3 MC_SHARDS=4 MC_N=40 || fail "$what: exited $?"
  expect_argv montecarlo -q -n 40 -j 1 --shard 3/4 -o ./shard_3.json

  # Refusals: exit 2 without calling quadsim.
  local refused
  # --array=0-3 (0-based), 0-2,4 (starts at 0, ends at M), 1-7:2 (gaps), and a task id 0 without the
  # MIN/MAX variables; --array=3 without MC_SHARDS, task 5 of MC_SHARDS=4, and an MC_SHARDS that is not
  # a positive integer.
  for refused in "0 4 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=3" \
                 "1 4 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=4" \
                 "3 4 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=7" \
                 "0 4" "5 4" "x 4" \
                 "3 1 SLURM_ARRAY_TASK_MIN=3 SLURM_ARRAY_TASK_MAX=3" \
                 "5 1 SLURM_ARRAY_TASK_MIN=5 SLURM_ARRAY_TASK_MAX=5 MC_SHARDS=4" \
                 "3 1 MC_SHARDS=four" "3 1 MC_SHARDS=0"; do
    what="refuses an array that is not 1-M: $refused"
    rc=0
    # shellcheck disable=SC2086
    task $refused 2>/dev/null || rc=$?
    [ "$rc" -eq 2 ] && [ ! -f "$work/argv" ] || fail "$what: exited $rc, quadsim called: $([ -f "$work/argv" ] && echo yes || echo no)"
  done
  what="refuses to run outside a job array"
  rc=0
  (cd "$work/stub" && env -i PATH="/usr/bin:/bin" STUB_LOG="$work/argv" bash "$script" 2>/dev/null) || rc=$?
  [ "$rc" -eq 2 ] && [ ! -f "$work/argv" ] || fail "$what: exited $rc"

  # The whole array with the real binary, merged with the script's merge step, equals a single run.
  mkdir -p "$work/slurm"
  local k
  for k in $(seq 1 "$m"); do
    what="real task $k of $m"
    task "$k" "$m" SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX="$m" SLURM_CPUS_PER_TASK=1 \
      QUADSIM="$bin" MC_N="$n" MC_OUT="$work/slurm" || fail "$what: exited $?"
    check shard "$work/slurm/shard_$k.json" "$k" "$m" "$n"
  done
  rc=0
  (cd "$work/slurm" && eval "${merge_line/build\/quadsim/$(printf '%q' "$bin")}") || rc=$?
  [ "$rc" -eq 0 ] || fail "the merge step exited $rc (1: a shard is missing, 2: the reports do not belong together)"
  check merged "$work/slurm/all.json" "$n"
  single_run
  check same "$work/single/single.json" "$work/slurm/all.json"
  echo "ok: tools/slurm_montecarlo.sh passes --shard K/M; its $m tasks, merged, equal the single run of $n" >&2
}

case "$mode" in
  parallel) test_parallel ;;
  slurm) test_slurm ;;
  *) echo "usage: $0 parallel|slurm QUADSIM SOURCE_DIR" >&2; exit 2 ;;
esac
