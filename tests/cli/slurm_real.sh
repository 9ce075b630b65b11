#!/usr/bin/env bash
# tools/slurm_montecarlo.sh under a real, private, single-node Slurm (docs/scale_out.md "A real Slurm"):
#   slurm_real.sh QUADSIM SOURCE_DIR
# Opt-in: without QUADSIM_SLURM_TEST=1 in the environment, without root, or without Debian's slurm-wlm
# and munge (not installed by tools/setup.sh) it prints "SKIP: ..." and exits 77 (ctest: skipped).
# Otherwise it starts its own munged, slurmctld and slurmd (ports 16817 and 16818), with their key,
# config, state and logs in one mktemp directory, and stops them on exit. Then, on the default study:
#   1. sbatch --wait --array=1-4 of the script (40 runs), merged: equal to a single run's report;
#   2. the same with the merge as an afterany job (sbatch --dependency=afterany:JOB --wrap ...);
#   3. a lost task (task 3 cancelled before it ran): merge exits 1 with complete: false and shard 3
#      missing; `sbatch --array=3` alone is refused by the script (Slurm says 1 task, 3-3), and
#      `MC_SHARDS=4 sbatch --array=3` re-runs it: merged, equal to the single run;
#   4. a task killed while it runs (scancel of task 3 of a 4000-run study): the merged report is
#      complete: false (merge exits 1 when the task left a partial shard); the task requeued (scontrol requeue) runs again, merged: equal to a single run.
# Reports are compared as tests/cli/scale_out.sh does: all but `timing`, `provenance` and the replay
# commands. Each step's wall time is printed. Exit 0 when all pass, 1 with a FAIL line otherwise.
set -euo pipefail

[ $# -eq 2 ] || { echo "usage: $0 QUADSIM SOURCE_DIR" >&2; exit 2; }
bin="$(realpath -m -- "$1")"
src="$(realpath -m -- "$2")"
script="$src/tools/slurm_montecarlo.sh"
python=/usr/bin/python3
ctld_port=16817
slurmd_port=16818
PATH="$PATH:/usr/sbin:/sbin"

skip() {
  echo "SKIP: $*"
  exit 77
}
[ "${QUADSIM_SLURM_TEST:-}" = 1 ] ||
  skip "a real Slurm is opt-in: run with QUADSIM_SLURM_TEST=1 (QUADSIM_SLURM_TEST=1 ctest -L slurm)"
for c in sbatch squeue sinfo scancel scontrol slurmctld slurmd munged; do
  command -v "$c" >/dev/null || skip "$c is not installed (Debian: apt-get install slurm-wlm munge)"
done
[ "$(id -u)" = 0 ] || skip "needs root (its slurmd runs the jobs as root)"

work=""
logs_tail() {
  [ -n "$work" ] || return 0
  local f
  for f in "$work"/log/*; do
    [ -f "$f" ] && { echo "--- tail of $f:"; tail -n 15 "$f"; } >&2
  done
  return 0
}
fail() {
  echo "FAIL: $*" >&2
  logs_tail
  exit 1
}
[ -x "$bin" ] || fail "no quadsim binary at $bin"
[ -x "$python" ] || fail "$python is missing"
[ -f "$script" ] || fail "no $script"
for p in "$ctld_port" "$slurmd_port"; do
  if (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
    fail "port $p is in use (another slurmctld/slurmd?); this test needs 127.0.0.1:$ctld_port-$slurmd_port"
  fi
done

work="$(mktemp -d /tmp/quadsim_slurm_real_XXXXXX)"
chmod 755 "$work"
mkdir -p "$work/munge" "$work/state" "$work/spool" "$work/log"
chmod 700 "$work/munge"
conf="$work/slurm.conf"
sock="$work/munge/munge.sock"
ctld_pid="" slurmd_pid="" munged_started=""

cleanup() {
  local rc=$?
  set +e
  if [ -n "$ctld_pid" ]; then
    scancel --quiet --user=root >/dev/null 2>&1
    for _ in $(seq 1 20); do  # let the job steps end before slurmd goes
      [ -z "$(squeue -h 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  local pid
  for pid in $slurmd_pid $ctld_pid; do
    kill "$pid" 2>/dev/null
  done
  for pid in $slurmd_pid $ctld_pid; do
    for _ in $(seq 1 20); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.25
    done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  [ -n "$munged_started" ] && munged --socket="$sock" --stop >/dev/null 2>&1
  if [ "${QUADSIM_SLURM_KEEP:-}" = 1 ]; then
    echo "kept $work" >&2
  else
    rm -rf "$work"
  fi
  exit "$rc"
}
trap cleanup EXIT

t_start=$EPOCHREALTIME
t_step=$t_start
timed() {  # timed LABEL: the wall time since the previous call
  local now=$EPOCHREALTIME
  awk -v a="$t_step" -v b="$now" -v l="$1" 'BEGIN { printf "time: %-70s %6.1f s\n", l, b - a }' >&2
  t_step=$now
}

# -- the daemons ------------------------------------------------------------------------------------
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$sock" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/log/munged.log" --seed-file="$work/munge/munged.seed" ||
  fail "munged did not start (exit $?)"
munged_started=1

host="$(hostname -s)"
cpus="$(nproc)"
[ "$cpus" -le 2 ] || cpus=2
cat >"$conf" <<EOF
# A private single-node Slurm for tests/cli/slurm_real.sh (no cgroups, no accounting).
ClusterName=quadsimtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
KillWait=5
MailProg=/bin/true
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
# The Slurm clients (and the jobs) read this config; nothing of an enclosing Slurm job or study leaks in.
while read -r v; do unset "$v"; done < <(compgen -e | grep -E '^(SLURM_|MC_)' || true)
export SLURM_CONF="$conf"

slurmctld -D -f "$conf" >"$work/log/slurmctld.out" 2>&1 &
ctld_pid=$!
slurmd -D -f "$conf" >"$work/log/slurmd.out" 2>&1 &
slurmd_pid=$!
state=""
for _ in $(seq 1 60); do
  state="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
  [ "$state" = idle ] && break
  kill -0 "$ctld_pid" 2>/dev/null || fail "slurmctld exited"
  kill -0 "$slurmd_pid" 2>/dev/null || fail "slurmd exited"
  sleep 0.5
done
[ "$state" = idle ] || fail "node $host is not idle after 30 s (sinfo says: ${state:-nothing})"
timed "munged, slurmctld, slurmd up, node idle"

# -- checks (as tests/cli/scale_out.sh) -------------------------------------------------------------
# The report checks (same, merged, incomplete, shard_state) are tests/cli/report_check.py's.
check() { "$python" "$src/tests/cli/report_check.py" "$@" || fail "check $1 failed (above)"; }

export QUADSIM="$bin"
qbin="$(printf '%q' "$bin")"
merge_cmd="$qbin merge shard_*.json -o all.json"
n=40
big=4000

single() {  # single N: $work/single_N.json, the report of one unsharded run
  (cd "$work" && "$bin" montecarlo -q -n "$1" -o "single_$1.json" >/dev/null) ||
    fail "quadsim montecarlo -q -n $1 -o single_$1.json exited $?"
}
# waits (at most $2 s, default 120) until no task of job $1 is pending or running
wait_gone() {
  for _ in $(seq 1 $((2 * ${2:-120}))); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  fail "job $1 still queued after ${2:-120} s: $(squeue -j "$1" 2>&1 | tail -n +2)"
}
merge_here() {  # merge_here: runs the merge step in the current directory; its exit code in $merge_rc
  merge_rc=0
  eval "$merge_cmd" >merge.out 2>&1 || merge_rc=$?
}

# -- 1. the array, merged ---------------------------------------------------------------------------
single "$n"
timed "single run: quadsim montecarlo -q -n $n"
mkdir "$work/array" && cd "$work/array"
export MC_N="$n"
rc=0
timeout 120 sbatch --quiet --wait --array=1-4 --cpus-per-task=1 "$script" || rc=$?
[ "$rc" -eq 0 ] || fail "sbatch --wait --array=1-4 exited $rc: $(cat slurm-*.out 2>/dev/null)"
timed "sbatch --wait --array=1-4 (4 tasks of $((n / 4)) runs)"
merge_here
[ "$merge_rc" -eq 0 ] || fail "merge exited $merge_rc: $(tail -n 3 merge.out)"
check merged all.json "$n"
check same "$work/single_$n.json" all.json
timed "merge"
echo "ok: the array's 4 shards, merged, equal the single run of $n" >&2

# -- 2. the merge as an afterany job ----------------------------------------------------------------
mkdir "$work/afterany" && cd "$work/afterany"
jid="$(sbatch --parsable --array=1-4 --cpus-per-task=1 "$script")" || fail "sbatch --array=1-4 exited $?"
rc=0
timeout 120 sbatch --quiet --wait --dependency=afterany:"$jid" --output=merge.out --wrap "$merge_cmd" || rc=$?
[ "$rc" -eq 0 ] || fail "the afterany merge job exited $rc: $(tail -n 3 merge.out)"
check merged all.json "$n"
check same "$work/single_$n.json" all.json
timed "array + afterany merge job (sbatch --wait on the merge)"
echo "ok: the afterany merge job's report equals the single run of $n" >&2

# -- 3. a lost task, re-run alone -------------------------------------------------------------------
mkdir "$work/lost" && cd "$work/lost"
jid="$(sbatch --parsable --hold --array=1-4 --cpus-per-task=1 "$script")" || fail "sbatch --hold exited $?"
scancel "${jid}_3" || fail "scancel ${jid}_3 exited $?"
scontrol release "$jid" || fail "scontrol release $jid exited $?"
rc=0
timeout 120 sbatch --quiet --wait --dependency=afterany:"$jid" --output=merge.out --wrap "$merge_cmd" || rc=$?
[ "$rc" -eq 1 ] || fail "with task 3 cancelled, the merge job exited $rc, expected 1: $(tail -n 3 merge.out)"
[ ! -e shard_3.json ] || fail "task 3 was cancelled, yet shard_3.json exists"
grep -F "missing" merge.out | grep -F "shard(s) [3] of 4" >&2 || fail "merge did not name shard 3 as missing"
check incomplete all.json "$n" 3
timed "array with task 3 cancelled + merge (exit 1, shard 3 missing)"
rc=0
timeout 60 sbatch --quiet --wait --array=3 --cpus-per-task=1 "$script" || rc=$?
[ "$rc" -eq 2 ] || fail "sbatch --array=3 without MC_SHARDS exited $rc, expected the script's refusal (2)"
grep -h "the array must be" slurm-*_3.out >&2 || fail "no refusal in slurm-*_3.out"
rm -f slurm-*_3.out
rc=0
MC_SHARDS=4 timeout 60 sbatch --quiet --wait --array=3 --cpus-per-task=1 "$script" || rc=$?
[ "$rc" -eq 0 ] || fail "MC_SHARDS=4 sbatch --array=3 exited $rc: $(cat slurm-*_3.out 2>/dev/null)"
merge_here
[ "$merge_rc" -eq 0 ] || fail "merge after the re-run exited $merge_rc: $(tail -n 3 merge.out)"
check merged all.json "$n"
check same "$work/single_$n.json" all.json
timed "re-run: sbatch --array=3 refused, MC_SHARDS=4 sbatch --array=3 + merge"
echo "ok: task 3 lost (merge: exit 1, complete false), re-run alone, merged: equal the single run of $n" >&2

# -- 4. a task killed while it runs, requeued -------------------------------------------------------
mkdir "$work/killed" && cd "$work/killed"
export MC_N="$big"
jid="$(sbatch --parsable --array=1-4 --cpus-per-task=1 "$script")" || fail "sbatch --array=1-4 exited $?"
for _ in $(seq 1 240); do
  [ "$(squeue -h -j "${jid}_3" -o %T 2>/dev/null)" = RUNNING ] && break
  sleep 0.25
done
[ "$(squeue -h -j "${jid}_3" -o %T 2>/dev/null)" = RUNNING ] || fail "task 3 of $big runs never ran"
sleep 1
scancel "${jid}_3" || fail "scancel ${jid}_3 exited $?"
wait_gone "$jid"
state="$(scontrol show job "${jid}_3" | grep -o 'JobState=[A-Z]*') $(scontrol show job "${jid}_3" | grep -o ' ExitCode=[0-9:]*')"
if [ -f shard_3.json ]; then
  kind="$("$python" "$src/tests/cli/report_check.py" shard_state shard_3.json)"
  [ "$kind" != complete ] || fail "task 3 finished before scancel reached it; raise big (now $big)"
else
  kind="none written"
fi
merge_here
[ "$kind" = "none written" ] || [ "$merge_rc" -eq 1 ] || fail "merge of a partial shard_3.json exited $merge_rc, expected 1"
check incomplete all.json "$big"
echo "killed task 3: $state, shard_3.json: $kind; merge exited $merge_rc, report complete: false" >&2
timed "array of $big runs with task 3 killed while running + merge"
scontrol requeue "${jid}_3" || fail "scontrol requeue ${jid}_3 exited $?"
# A requeued job waits about two minutes before it is eligible again; start it now.
scontrol update JobId="${jid}_3" StartTime=now || fail "scontrol update JobId=${jid}_3 StartTime=now exited $?"
wait_gone "${jid}_3"
scontrol show job "${jid}_3" | grep -q 'JobState=COMPLETED' ||
  fail "requeued task 3: $(scontrol show job "${jid}_3" | grep -o 'JobState=[A-Z]*')"
merge_here
[ "$merge_rc" -eq 0 ] || fail "merge after the requeue exited $merge_rc: $(tail -n 3 merge.out)"
check merged all.json "$big"
timed "requeue of task 3 (scontrol requeue, StartTime=now) + merge"
single "$big"
check same "$work/single_$big.json" all.json
timed "single run: quadsim montecarlo -q -n $big"
echo "ok: task 3 killed while running, requeued, merged: equal the single run of $big" >&2

t_step=$t_start
timed "all"
