#!/usr/bin/env python3
"""Add a violation of a Theorem 2 claim to the counterexample corpus (tests/counterexamples/, issue 17).

Every case is one small JSON document, schema "quadsim.counterexample/1":

  schema        "quadsim.counterexample/1"
  id            file name without .json
  source        where it came from: {kind, text, report?, index?, seed?, config_hash?, claim?}
  config        the resolved config it was flown with (no initial_state; the vehicle embedded)
  initial_state the explicit initial state: position [m], velocity [m/s], body_rate [rad/s],
                attitude.quaternion [w, x, y, z] (17 significant digits: bit-exact)
  status        how the flight ended ("ok")
  assumptions   "inside" / "outside" / "unknown" (Theorem 2's assumptions for this flight)
  violations    [{claim, value, threshold}]: every Theorem 2 claim that failed

ctest replays every case (tests/montecarlo/test_counterexamples.cpp): it must still fly with its status
and still fail each listed claim, with the same assumptions status, so a change that "fixes" a case by
accident, or breaks the detector, is seen.

Sources (the case is flown once more with `quadsim run` to record its verdicts; a start that violates
no Theorem 2 claim, or whose flight is not ok, is refused and nothing is written):

  --montecarlo REPORT --index I   run I of a Monte-Carlo report (flown by `quadsim run --replay`,
                                  bit for bit as in the study)
  --importance REPORT --claim C   the worst point of claim C in a `montecarlo --importance ce` report
  --falsify REPORT                the `best` initial state of a `quadsim falsify` report
  --state FILE [--all]            {source, config, initial_state} (or a list of them, e.g. the
                                  violations file of bench/quadsim_importance_bench); --all adds each

Examples:
  tools/add_counterexample.py --montecarlo out/mc10k.json --index 9874 --id default_seed1_run9874
  tools/add_counterexample.py --state out/bench_violations.json --all

Exit codes: 0 written; 1 not a violation (or the flight failed); 2 bad arguments or input.
"""
import argparse
import datetime
import json
import os
import re
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__
import _common  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMA = "quadsim.counterexample/1"


def die(code, msg):
    _common.fail("add_counterexample", msg, code, error=False)


def load(path, schema=None, prefix=False, require_object=True):
    """The JSON document at `path` (with `schema`: a report of that schema); exit 2 naming the file otherwise."""
    try:
        doc = _common.load_json(path, "file", require_object=require_object)
        return _common.check_schema(doc, path, schema, prefix) if schema else doc
    except _common.InputError as e:
        die(2, str(e))


def report_name(path):
    """The report as recorded: relative to the repository when inside it, else its absolute path."""
    full = os.path.abspath(path)
    return os.path.relpath(full, ROOT) if full.startswith(ROOT + os.sep) else full


def run_quadsim(quadsim, args):
    p = subprocess.run([quadsim] + args, capture_output=True, text=True)
    if p.returncode not in (0, 3):  # 3: the flight's status or claims; the summary is still printed
        die(1, f"quadsim {' '.join(args)} failed (exit {p.returncode}): {p.stderr.strip()}")
    try:
        return json.loads(p.stdout)
    except ValueError:
        die(1, f"quadsim {' '.join(args)} printed no JSON summary: {p.stderr.strip()}")


def fly(quadsim, config, initial_state):
    """Flies config + initial_state with `quadsim run --json`; returns its summary."""
    doc = dict(config)
    doc["initial_state"] = initial_state
    doc.pop("montecarlo", None)  # not needed to fly one start (and a study's section is validated)
    with tempfile.TemporaryDirectory() as d:
        cfg = os.path.join(d, "case.json")
        with open(cfg, "w") as f:
            json.dump(doc, f)
        return run_quadsim(quadsim, ["run", cfg, "--json", "-o", os.path.join(d, "out")])


def case_from(summary, source, case_id, allow_status):
    claims = summary["claims"]
    violations = [{"claim": c, "value": claims[c].get("value"), "threshold": claims[c].get("threshold")}
                  for c in claims.get("theorem2_claims", []) if claims[c].get("holds") is False]
    status = summary.get("status")
    if status != "ok" and not allow_status:
        die(1, f"{source['text']}: the flight ended '{status}', not ok: not added (a solver failure judges nothing; "
               "--allow-status to add a diverged flight anyway)")
    if not violations:
        die(1, f"{source['text']}: no Theorem 2 claim fails: not a violation, nothing written")
    config = dict(summary["config"])
    initial_state = config.pop("initial_state")
    return {
        "schema": SCHEMA,
        "id": case_id,
        "source": source,
        "config": config,
        "initial_state": initial_state,
        "status": status,
        "assumptions": claims["theorem2_assumptions"]["status"],
        "violations": violations,
        "added": datetime.date.today().isoformat(),
    }


def write_case(case, out_dir, force):
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", case["id"]):
        die(2, f"--id: {case['id']!r}: letters, digits, _ . - only")
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        die(2, f"--out: {out_dir} is not a folder")
    path = os.path.join(out_dir, case["id"] + ".json")
    if os.path.exists(path) and not force:
        die(2, f"{path} exists (--force to replace it)")
    _common.check_output_path("add_counterexample", path, "--id")
    # atomic: a half-written case is never seen, a failed write leaves no temporary (the folder is created)
    _common.write_text(path, json.dumps(case, indent=1) + "\n", prefix=".tmp_")
    v = ", ".join(f"{x['claim']} {x['value']:.4g} < {x['threshold']}" for x in case["violations"])
    print(f"{path}: {case['source']['text']} ({case['assumptions']}): {v}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--montecarlo", metavar="REPORT")
    src.add_argument("--importance", metavar="REPORT")
    src.add_argument("--falsify", metavar="REPORT")
    src.add_argument("--state", metavar="FILE")
    ap.add_argument("--index", type=int, help="run index (--montecarlo)")
    ap.add_argument("--claim", help="claim whose worst point to add (--importance)")
    ap.add_argument("--all", action="store_true", help="add every entry of a --state list")
    ap.add_argument("--id", help="case id (file name); default derived from the source")
    ap.add_argument("--text", help="source text to record (default derived)")
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "counterexamples"), help="corpus folder")
    ap.add_argument("--quadsim", default=os.environ.get("QUADSIM", os.path.join(ROOT, "build", "quadsim")))
    ap.add_argument("--force", action="store_true", help="replace an existing case")
    ap.add_argument("--allow-status", action="store_true", help="also add a flight that is not ok")
    a = ap.parse_args()
    if not os.access(a.quadsim, os.X_OK):
        die(2, f"--quadsim: {a.quadsim} is not an executable (build it, or set QUADSIM)")

    if a.montecarlo:
        if a.index is None:
            die(2, "--montecarlo needs --index I")
        rep = load(a.montecarlo, "quadsim.montecarlo/", prefix=True)
        with tempfile.TemporaryDirectory() as d:
            summary = run_quadsim(a.quadsim, ["run", "--replay", a.montecarlo, "--index", str(a.index), "--json",
                                              "-o", os.path.join(d, "out")])
        h = rep.get("config_hash", "")
        source = {"kind": "montecarlo", "report": report_name(a.montecarlo), "index": a.index,
                  "seed": rep.get("seed"), "config_hash": h,
                  "text": a.text or f"montecarlo config {h} seed {rep.get('seed')} run {a.index}"}
        cid = a.id or f"mc_{h[:8]}_seed{rep.get('seed')}_run{a.index}"
        write_case(case_from(summary, source, cid, a.allow_status), a.out, a.force)
    elif a.importance:
        rep = load(a.importance, "quadsim.importance/1")
        names = list(rep["claims"].keys())
        claim = a.claim or (names[0] if len(names) == 1 else None)
        if claim not in rep["claims"]:
            die(2, f"--claim: one of {', '.join(names)}")
        worst = rep["claims"][claim].get("worst")
        if not worst:
            die(1, f"{a.importance}: {claim} has no worst point")
        summary = fly(a.quadsim, rep["config"], worst["initial_state"])
        h = rep.get("config_hash", "")
        source = {"kind": "importance", "report": report_name(a.importance), "claim": claim,
                  "seed": rep.get("seed"), "config_hash": h, "stage": worst.get("stage"), "index": worst.get("index"),
                  "text": a.text or f"importance (ce) config {h} seed {rep.get('seed')} worst point of {claim}"}
        cid = a.id or f"is_{h[:8]}_seed{rep.get('seed')}_{claim}"
        write_case(case_from(summary, source, cid, a.allow_status), a.out, a.force)
    elif a.falsify:
        rep = load(a.falsify)
        best = rep.get("best") or {}
        state = best.get("initial_state")
        if not state or "config" not in rep:
            die(2, f"{a.falsify}: no best.initial_state and config (a quadsim falsify report?)")
        summary = fly(a.quadsim, rep["config"], state)
        h = rep.get("config_hash", "")
        source = {"kind": "falsify", "report": report_name(a.falsify), "config_hash": h,
                  "schema": rep.get("schema"), "text": a.text or f"falsify config {h} best"}
        cid = a.id or f"falsify_{h[:8]}"
        write_case(case_from(summary, source, cid, a.allow_status), a.out, a.force)
    else:
        entries = load(a.state, require_object=False)
        if isinstance(entries, dict):
            entries = [entries]
        if len(entries) > 1 and not a.all:
            die(2, f"{a.state} holds {len(entries)} starts: --all to add each")
        for k, e in enumerate(entries):
            if "config" not in e or "initial_state" not in e:
                die(2, f"{a.state}[{k}]: needs config and initial_state")
            summary = fly(a.quadsim, e["config"], e["initial_state"])
            text = e.get("source") or a.text or f"{a.state}[{k}]"
            source = {"kind": "state", "text": text}
            cid = a.id if a.id and len(entries) == 1 else re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")
            write_case(case_from(summary, source, cid, a.allow_status), a.out, a.force)


if __name__ == "__main__":
    main()
