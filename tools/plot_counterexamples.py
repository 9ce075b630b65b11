#!/usr/bin/python3
"""Where the claims break: the counterexample corpus (tests/counterexamples/*.json, schema
quadsim.counterexample/1) by initial tilt and body rate, over the study's map (the runs of a quadsim
montecarlo report: inside the assumptions, outside, and the runs that failed a Theorem 2 claim).

    tools/plot_counterexamples.py out/mc_default.json --corpus tests/counterexamples --output docs/img/counterexamples.png

Tilt is the angle between body z and inertial z of the case's initial attitude (Hamilton, scalar first,
z up); body rate is ‖ω_B(0)‖. Exit 2 for an unreadable input, naming it.
"""
import argparse
import glob
import math
import os
import sys

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helpers below
import _common  # noqa: E402
import _plotlib as pl  # noqa: E402  (headless matplotlib; a missing one exits 2 with an install hint)
from _plotlib import plt  # noqa: E402


def tilt_deg(q):
    """Angle between body z and inertial z [deg] of q = (w, x, y, z): R33 = 1 − 2(x² + y²) of the unit q."""
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    r33 = 1.0 - 2.0 * (x * x + y * y) / n2
    return math.degrees(math.acos(max(-1.0, min(1.0, r33))))


def load_corpus(folder):
    cases = []
    for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
        c = _common.load_report(path, "quadsim.counterexample/1", "counterexample case")
        s = c["initial_state"]
        cases.append({
            "tilt": tilt_deg(s["attitude"]["quaternion"]),
            "rate": math.sqrt(sum(v * v for v in s["body_rate"])),
            "inside": c.get("assumptions") == "inside",
            "claims": [v["claim"] for v in c.get("violations", [])],
            "id": c.get("id", os.path.basename(path)),
        })
    return cases


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report", help="a quadsim.montecarlo/2 report: the study's map")
    ap.add_argument("--corpus", default="tests/counterexamples", help="folder of counterexample cases")
    ap.add_argument("--output", "-o", default="counterexamples.png", help="image file (default counterexamples.png)")
    ap.add_argument("--dpi", type=int, default=110)
    a = ap.parse_args()
    _common.check_output_path("plot_counterexamples", a.output)
    try:
        rep = pl.load_report(a.report, "quadsim.montecarlo/2")
    except pl.InputError as e:
        _common.fail("plot_counterexamples", str(e), error=False)
    try:
        cases = load_corpus(a.corpus)
    except (pl.InputError, OSError, ValueError, KeyError) as e:
        _common.fail("plot_counterexamples", f"{a.corpus}: {e}", error=False)
    runs = rep["runs"]
    tilt, rate, where = runs["tilt0_deg"], runs["body_rate0"], runs["assumptions"]
    fails = [t is False for t in runs["theorem2_claims_hold"]]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [3, 2]})
    rate_max = max(rate) if rate else 1.0
    for k, ax in enumerate(axes):
        zoom = k == 1  # right panel: the needle, tilt >= 160 deg, the study's rate range
        for label, keep, style in (("study runs inside the assumptions", "inside", dict(c="0.8", s=4)),
                                   ("study runs outside", "outside", dict(c="tab:blue", s=10))):
            idx = [i for i, w in enumerate(where) if w == keep]
            ax.scatter([tilt[i] for i in idx], [rate[i] for i in idx], label=f"{label} ({len(idx)})", **style)
        idx = [i for i, f in enumerate(fails) if f]
        if idx:
            ax.scatter([tilt[i] for i in idx], [rate[i] for i in idx], facecolors="none", edgecolors="k", s=60,
                       label=f"study runs failing a Theorem 2 claim ({len(idx)})")
        for inside, style, label in ((False, dict(marker="o", c="tab:orange", s=36), "corpus, outside the assumptions"),
                                     (True, dict(marker="X", c="tab:red", s=90), "corpus, INSIDE the assumptions")):
            sel = [c for c in cases if c["inside"] == inside]
            if sel:
                ax.scatter([c["tilt"] for c in sel], [c["rate"] for c in sel], label=f"{label} ({len(sel)})",
                           zorder=3, **style)
        ax.set_xlabel("initial tilt [deg]")
        ax.set_ylabel("initial body rate ‖ω(0)‖ [rad/s]")
        ax.grid(alpha=0.3)
        if zoom:
            ax.set_xlim(160, 180.5)
            ax.set_ylim(-0.02, 1.1 * rate_max)
            hidden = sum(1 for c in cases if c["rate"] > 1.1 * rate_max or c["tilt"] < 160)
            ax.set_title(f"tilt ≥ 160°, the study's rates ({hidden} corpus cases outside this window)", fontsize=9)
        else:
            ax.set_title(f"Counterexamples over the study's map ({len(tilt)} runs, {len(cases)} corpus cases)",
                         fontsize=10)
            ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    try:  # a missing folder is created; written as every tool writes (_common.write_output)
        pl.save_figure_atomically(fig, a.output, a.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        _common.fail("plot_counterexamples", f"cannot write {a.output}: {e}", _common.EXIT_RUNTIME, error=False)
    _common.say(f"wrote {a.output}: {len(cases)} corpus cases over {len(tilt)} runs", a.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
