#!/bin/bash
#SBATCH --job-name=quadsim-mc
#SBATCH --cpus-per-task=4
#SBATCH --output=slurm-%A_%a.out
# A quadsim Monte-Carlo study as a Slurm job array: array task K of M runs slice K/M of the same study,
#   quadsim montecarlo -q -n N -j CPUS --shard K/M -o shard_K.json
# with K = SLURM_ARRAY_TASK_ID and M = SLURM_ARRAY_TASK_COUNT, so the array must be 1-based and
# contiguous (--array=1-M, a throttle such as 1-M%8 is fine). From the repository's root:
#   sbatch --array=1-64 tools/slurm_montecarlo.sh [MONTECARLO OPTIONS...]
# Variables (sbatch passes the submitting environment on by default):
#   QUADSIM     the binary (default build/quadsim, relative to the directory sbatch was run from)
#   MC_N        number of runs of the whole study (default 1000000)
#   MC_CONFIG   configuration file (default: the embedded study, configs/montecarlo_default.json)
#   MC_SEED     seed (default: montecarlo.seed of the config)
#   MC_OUT      directory of the shard reports (default .)
#   MC_SHARDS   M, for an array that is not 1-M: re-running lost tasks only, e.g. task 17 of 64,
#                 MC_SHARDS=64 sbatch --array=17 tools/slurm_montecarlo.sh
#               (default SLURM_ARRAY_TASK_COUNT; with MC_SHARDS any task ids in 1..MC_SHARDS are taken)
# Further arguments go to `quadsim montecarlo` as they are, e.g. --set controller.k_q=2.
# Threads: -j SLURM_CPUS_PER_TASK (1 outside Slurm); the report does not depend on it.
#
# Merge step, once every task has finished (exit 1 and complete: false if a shard is missing; the
# partial shard of a task killed while it ran gives complete: false with exit 0):
#   build/quadsim merge shard_*.json -o all.json
# or let Slurm run it after the array (afterany, not afterok: a shard whose runs fail a claim exits 3
# after writing its report; merge itself names any shard that is missing):
#   jid=$(sbatch --parsable --array=1-64 tools/slurm_montecarlo.sh)
#   sbatch --dependency=afterany:"$jid" --wrap "build/quadsim merge shard_*.json -o all.json"
set -euo pipefail

die() {
  echo "slurm_montecarlo: error: $*" >&2
  exit 2
}

[ -n "${SLURM_ARRAY_TASK_ID:-}" ] && [ -n "${SLURM_ARRAY_TASK_COUNT:-}" ] ||
  die "not a task of a Slurm job array (submit with: sbatch --array=1-M tools/slurm_montecarlo.sh)"
task="$SLURM_ARRAY_TASK_ID"
if [ -n "${MC_SHARDS:-}" ]; then
  # Some tasks of an M-shard study (a re-run of lost ones): Slurm's task count is not M.
  [[ "$MC_SHARDS" =~ ^[1-9][0-9]*$ ]] || die "MC_SHARDS must be a positive integer (got $MC_SHARDS)"
  count="$MC_SHARDS"
else
  count="$SLURM_ARRAY_TASK_COUNT"
  # --shard K/M needs 1 <= K <= M, and an array that starts at 0 or has gaps (0-63, 1-127:2) would lose
  # shards: the array must be exactly 1..M (or MC_SHARDS must say M).
  [ "${SLURM_ARRAY_TASK_MIN:-1}" = "1" ] && [ "${SLURM_ARRAY_TASK_MAX:-$count}" = "$count" ] ||
    die "the array must be --array=1-$count (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?} with $count tasks; to re-run some tasks of an M-shard study, set MC_SHARDS=M)"
fi
[[ "$task" =~ ^[1-9][0-9]*$ && "$count" =~ ^[1-9][0-9]*$ ]] && [ "$task" -le "$count" ] ||
  die "array task $task of $count is not in 1..$count"

quadsim="${QUADSIM:-build/quadsim}"
out="${MC_OUT:-.}"
args=(montecarlo -q -n "${MC_N:-1000000}" -j "${SLURM_CPUS_PER_TASK:-1}")
[ -n "${MC_CONFIG:-}" ] && args+=(--config "$MC_CONFIG")
[ -n "${MC_SEED:-}" ] && args+=(--seed "$MC_SEED")
args+=(--shard "${task}/${count}" -o "${out}/shard_${task}.json" "$@")

exec "$quadsim" "${args[@]}"
