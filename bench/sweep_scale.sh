#!/usr/bin/env bash
# The sweep's numbers (docs/sweep.md "Numbers"): a 2-D sweep of K x K points x N runs of the default study
# over controller.k_q x controller.lambda_u, its wall time at -j 2, its speed-up from -j 1 to -j 2 (A/B
# interleaved: 1, 2, 1, 2 on a smaller grid, the ratio of the sums), and M shards merged against the
# unsharded report, byte for byte once provenance is left out.
#
#   bench/sweep_scale.sh [K] [N] [OUT]     default 20 x 20 points x 200 runs, out/sweep_scale; QUADSIM overrides
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
k="${1:-20}"
n="${2:-200}"
out="${3:-out/sweep_scale}"
q="${QUADSIM:-$here/build/quadsim}"
mkdir -p "$out"
grid=(--vary "controller.k_q=lin:0.5:3:$k" --vary "controller.lambda_u=lin:0.05:1:$k")
secs() { local t0 t1; t0=$(date +%s.%N); "$@"; t1=$(date +%s.%N); awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}'; }
full=$(secs "$q" sweep "${grid[@]}" -n "$n" -j 2 -q -o "$out/full.json")
echo "sweep_scale: $k x $k points x $n runs at -j 2: $full s"
# A/B, interleaved, on a quarter of the runs per point.
small=(--vary "controller.k_q=lin:0.5:3:$k" --vary "controller.lambda_u=lin:0.05:1:$k" -n $((n / 4)) -q)
one=0; two=0
for rep in 1 2; do
  t=$(secs "$q" sweep "${small[@]}" -j 1 -o "$out/j1.json"); one=$(awk -v a="$one" -v b="$t" 'BEGIN{print a+b}')
  t=$(secs "$q" sweep "${small[@]}" -j 2 -o "$out/j2.json"); two=$(awk -v a="$two" -v b="$t" 'BEGIN{print a+b}')
done
echo "sweep_scale: $k x $k x $((n / 4)): -j 1 ${one} s, -j 2 ${two} s (two runs each, interleaved): speed-up $(awk -v a="$one" -v b="$two" 'BEGIN{printf "%.2f", a/b}')"
for s in 1 2 3 4; do "$q" sweep "${grid[@]}" -n "$n" -j 2 -q --shard "$s/4" -o "$out/shard$s.json"; done
"$q" merge "$out"/shard{1,2,3,4}.json -o "$out/merged.json" > /dev/null 2>&1
/usr/bin/python3 - "$out/full.json" "$out/merged.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for r in (a, b):
    r.pop("provenance", None)
same = json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
print("sweep_scale: 4 shards merged", "equal the unsharded report" if same else "DIFFER from the unsharded report")
sys.exit(0 if same else 1)
PY
