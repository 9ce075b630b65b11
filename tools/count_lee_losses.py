#!/usr/bin/env python3
"""Count why Lee's controller loses starts in a `quadsim compare` report (schema quadsim.compare/1).

For every configuration it prints the recovered fraction with its exact two-sided 95 % Clopper-Pearson
interval (computed here, independently of the report's `recovered_interval_95`, and checked against it).
For every Lee configuration it classifies each start that did not recover by the law's first sample
(the report's per-run `lee_runs` keys, computed by quadsim from the law at t = 0):

    thrust_nonpositive  f(0) = A . R e_z <= 0 N (the commanded thrust points the wrong way)
    yaw_clip            f(0) > 0 and >= 3 rotors commanded to Omega_i^2 <= 0 (clipped to zero)
      ..._by_yaw          of those: with the yaw torque M_z(0) set to zero, fewer than 3 are clipped
      ..._not_by_yaw      of those: still >= 3 clipped without the yaw torque
    other               f(0) > 0 and at most 2 rotors clipped
    law_undefined       the law is undefined at t = 0 (f0 null)

and counts the same classes over all starts (how many of each recovered). With two or more
configurations it prints the paired table of each pair (common random numbers: run i is the same start
in every configuration): recovered by both, by only one, by neither, and the exact two-sided McNemar
p-value of the discordant pairs.

Usage: tools/count_lee_losses.py REPORT.json [--json]   (exit 0; 2 on unusable input)
Standard library only.
"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _common  # noqa: E402

SCHEMA = "quadsim.compare/1"


def fail(message):
    _common.fail("count_lee_losses", message, 2)


def binom_cdf(k, n, p):
    """P(X <= k) for X ~ Binomial(n, p), summed in log space (exact to rounding for n of a few thousand)."""
    if k < 0:
        return 0.0
    if k >= n:
        return 1.0
    if p <= 0.0:
        return 1.0
    if p >= 1.0:
        return 0.0
    lp, lq = math.log(p), math.log1p(-p)
    terms = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) + i * lp + (n - i) * lq
             for i in range(k + 1)]
    top = max(terms)
    return min(1.0, math.exp(top) * sum(math.exp(t - top) for t in terms))


def _bisect(f, lo=0.0, hi=1.0, steps=80):
    """The root of the decreasing-in-p function f on [lo, hi] (f(lo) >= 0 >= f(hi))."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def clopper_pearson(k, n, confidence=0.95):
    """Exact two-sided interval [lo, hi] of the probability behind k successes in n trials."""
    if n == 0:
        return [0.0, 1.0]
    a = 1.0 - confidence
    # lo: P(X >= k | lo) = a/2, i.e. 1 - cdf(k - 1) = a/2; hi: P(X <= k | hi) = a/2.
    lo = 0.0 if k == 0 else _bisect(lambda p: a / 2 - (1.0 - binom_cdf(k - 1, n, p)))
    hi = 1.0 if k == n else _bisect(lambda p: binom_cdf(k, n, p) - a / 2)
    return [lo, hi]


def mcnemar_exact(b, c):
    """Two-sided exact McNemar p-value of b and c discordant pairs (binomial test of b in b + c at 1/2)."""
    n = b + c
    if n == 0:
        return 1.0
    return min(1.0, 2.0 * binom_cdf(min(b, c), n, 0.5))


def classify(f0, clipped, clipped_no_yaw):
    """The class of one start from the law's first sample (see the module doc)."""
    if f0 is None:
        return "law_undefined"
    if f0 <= 0.0:
        return "thrust_nonpositive"
    if clipped is not None and clipped >= 3:
        return "yaw_clip_by_yaw" if clipped_no_yaw is not None and clipped_no_yaw < 3 else "yaw_clip_not_by_yaw"
    return "other"


CLASSES = ["thrust_nonpositive", "yaw_clip_by_yaw", "yaw_clip_not_by_yaw", "other", "law_undefined"]


def lee_counts(cfg):
    """Per class: starts, recovered and lost, over the configuration's runs."""
    runs, lee = cfg["runs"], cfg["lee_runs"]
    n = len(runs["index"])
    for key in ("f0", "rotors_clipped0", "rotors_clipped0_without_yaw"):
        if len(lee.get(key, [])) != n:
            fail(f"configuration {cfg['name']}: lee_runs.{key} missing or not one entry per run "
                 "(a report from a quadsim without the first-sample keys?)")
    out = {c: {"starts": 0, "recovered": 0, "lost": 0, "runs_lost": []} for c in CLASSES}
    for i in range(n):
        c = classify(lee["f0"][i], lee["rotors_clipped0"][i], lee["rotors_clipped0_without_yaw"][i])
        out[c]["starts"] += 1
        if runs["recovered"][i]:
            out[c]["recovered"] += 1
        else:
            out[c]["lost"] += 1
            out[c]["runs_lost"].append(runs["index"][i])
    return out


def summary(cfg):
    """Recovered k of n with the interval computed here and the report's (checked to agree)."""
    k, n = int(cfg["recovered"]), int(cfg["finished"])
    ci = clopper_pearson(k, n)
    rep = cfg.get("recovered_interval_95")
    if rep is not None and max(abs(rep[0] - ci[0]), abs(rep[1] - ci[1])) > 1e-7:
        fail(f"configuration {cfg['name']}: the report's recovered_interval_95 {rep} disagrees with the exact "
             f"interval {ci} computed here")
    return {"name": cfg["name"], "controller": cfg["controller"], "recovered": k, "finished": n,
            "fraction": k / n if n else None, "interval_95": ci, "report_interval_95": rep}


def paired(a, b):
    """The 2x2 table of two configurations over the same starts."""
    ra, rb = a["runs"], b["runs"]
    if ra["index"] != rb["index"]:
        fail(f"configurations {a['name']} and {b['name']} did not fly the same runs")
    both = sum(1 for x, y in zip(ra["recovered"], rb["recovered"]) if x and y)
    only_a = sum(1 for x, y in zip(ra["recovered"], rb["recovered"]) if x and not y)
    only_b = sum(1 for x, y in zip(ra["recovered"], rb["recovered"]) if y and not x)
    neither = len(ra["index"]) - both - only_a - only_b
    return {"a": a["name"], "b": b["name"], "both": both, "only_a": only_a, "only_b": only_b, "neither": neither,
            "mcnemar_p": mcnemar_exact(only_a, only_b)}


def load(path):
    try:
        rep = _common.load_json(path, "report")
    except _common.InputError as e:
        fail(str(e))
    if rep.get("schema") != SCHEMA:
        fail(f"{path} is not a {SCHEMA} report")
    if not rep.get("configurations"):
        fail(f"{path} has no configurations")
    return rep


def analyse(rep):
    cfgs = rep["configurations"]
    result = {"n": rep["n"], "seed": rep["seed"], "complete": rep["complete"],
              "configurations": [summary(c) for c in cfgs], "lee": {}, "paired": []}
    for c in cfgs:
        if c["controller"] == "lee":
            result["lee"][c["name"]] = lee_counts(c)
    for i in range(len(cfgs)):
        for j in range(i + 1, len(cfgs)):
            result["paired"].append(paired(cfgs[i], cfgs[j]))
    return result


def print_text(res):
    print(f"n = {res['n']}, seed = {res['seed']}, complete = {res['complete']}")
    print(f"{'configuration':<22} {'recovered':>11} {'fraction':>9}  95 % Clopper-Pearson")
    for s in res["configurations"]:
        lo, hi = s["interval_95"]
        print(f"{s['name']:<22} {s['recovered']:>5} / {s['finished']:<4} {100 * s['fraction']:>8.1f}%  "
              f"[{100 * lo:.1f}, {100 * hi:.1f}] %")
    for name, counts in res["lee"].items():
        lost = sum(v["lost"] for v in counts.values())
        print(f"\n{name}: {lost} starts lost; by the law's first sample")
        print(f"  {'class':<22} {'lost':>5} {'starts':>7} {'recovered':>10}  first lost runs")
        for c in CLASSES:
            v = counts[c]
            print(f"  {c:<22} {v['lost']:>5} {v['starts']:>7} {v['recovered']:>10}  {v['runs_lost'][:8]}")
    if res["paired"]:
        print(f"\n{'pair (a, b)':<44} {'both':>5} {'only a':>7} {'only b':>7} {'neither':>8}  McNemar p")
        for p in res["paired"]:
            print(f"{p['a'] + ', ' + p['b']:<44} {p['both']:>5} {p['only_a']:>7} {p['only_b']:>7} {p['neither']:>8}"
                  f"  {p['mcnemar_p']:.3g}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("report", help="a quadsim.compare/1 report (quadsim compare ... -o FILE)")
    ap.add_argument("--json", action="store_true", help="print the counts as JSON")
    a = ap.parse_args(argv)
    res = analyse(load(a.report))
    if a.json:
        json.dump(res, sys.stdout, indent=1)
        print()
    else:
        print_text(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
