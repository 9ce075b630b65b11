#!/usr/bin/python3
"""Checks on Monte-Carlo reports, shared by the scale-out recipe tests (tests/cli/scale_out.sh and
tests/cli/slurm_real.sh). Reports are compared as tests/montecarlo/test_batch.cpp does: everything but
`timing`, `provenance` and the replay commands (which name the report's own file) must be equal.

  report_check.py same A B           A and B are equal (as above)
  report_check.py shard FILE K M N   FILE is the complete report of shard K of M of an N-run study
  report_check.py merged FILE N      FILE is a complete merged report of all N runs
  report_check.py incomplete FILE N [K]
                                     FILE is marked complete: false with fewer than N runs (and names
                                     shard K as missing, if given)
  report_check.py shard_state FILE   prints "complete" or "partial (F of the slice's S runs)"
Exit 0 when the check holds, 1 with the reason on stderr otherwise."""
import json
import sys


def load(p):
    with open(p) as f:
        return json.load(f)


def strip(r):
    r = dict(r)
    r.pop("timing", None)
    r.pop("provenance", None)
    for runs in r.get("worst_runs", {}).values():
        for w in runs:
            w.pop("replay", None)
    return r


def main(what, args):
    if what == "same":
        a, b = (strip(load(p)) for p in args)
        diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        if diff:
            sys.exit(f"{args[1]} differs from {args[0]} in: {', '.join(diff)}")
    elif what == "shard":
        r, k, m, n = load(args[0]), int(args[1]), int(args[2]), int(args[3])
        s = r["shard"]
        problems = []
        if (s["index"], s["count"]) != (k, m):
            problems.append(f"shard {s['index']}/{s['count']}, expected {k}/{m}")
        if r["n"] != n or r["complete"] is not True:
            problems.append(f"n {r['n']}, complete {r['complete']}, expected n {n} and complete")
        if r["finished"] != s["end"] - s["begin"] or not 0 < r["finished"] < n:
            problems.append(f"finished {r['finished']} runs for the slice [{s['begin']}, {s['end']})")
        if problems:
            sys.exit(f"{args[0]}: " + "; ".join(problems))
    elif what == "merged":
        r, n = load(args[0]), int(args[1])
        if r["complete"] is not True or r["finished"] != n or r.get("missing_shards"):
            sys.exit(f"{args[0]}: complete {r['complete']}, finished {r['finished']} of {n}, "
                     f"missing shards {r.get('missing_shards')}")
    elif what == "incomplete":
        r, n = load(args[0]), int(args[1])
        if r["complete"] is not False or not r["finished"] < n:
            sys.exit(f"{args[0]}: complete {r['complete']}, finished {r['finished']} of {n}, expected incomplete")
        if len(args) > 2 and (r.get("missing_shards") or {}).get("indices") != [int(args[2])]:
            sys.exit(f"{args[0]}: missing shards {r.get('missing_shards')}, expected [{args[2]}]")
    elif what == "shard_state":
        r = load(args[0])
        s = r["shard"]
        print("complete" if r["complete"] else f"partial ({r['finished']} of the slice's {s['end'] - s['begin']} runs)")
    else:
        sys.exit(f"report_check.py: unknown check {what}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
