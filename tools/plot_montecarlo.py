#!/usr/bin/python3
"""Render a quadsim Monte-Carlo report (schema "quadsim.montecarlo/2") as a PNG.

Top row: histograms of the per-run minimum ||u_d|| [m/s^2], minimum q~0 [-] and fitted Lyapunov decay rate [1/s]
(null values skipped; runs inside / outside Theorem 2's assumptions stacked; the thresholds of
report["config"]["checks"] marked). Bottom row: the outcome of every run over initial tilt angle x initial body-rate
norm and over initial tilt angle x initial speed -- where a reader sees the region in which the claims hold.

Examples:
    tools/plot_montecarlo.py out/mc/report.json                  # -> out/mc/report.png
    tools/plot_montecarlo.py out/mc/report.json --output docs/montecarlo.png --dpi 80

Exit codes: 0 written, 1 rendering/writing failed, 2 usage error or missing/invalid input.
"""

import argparse
import math
import os
import sys

import numpy as np

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helper below
import _plotlib as pl  # noqa: E402
from _plotlib import plt  # noqa: E402

PROG = "plot_montecarlo.py"
SCHEMA = "quadsim.montecarlo/2"
SMALL = 8

NUMERIC_COLUMNS = ("tilt0_deg", "body_rate0", "speed0", "min_ud_norm", "min_qtilde0", "decay_rate")
BOOL_COLUMNS = ("inside_assumptions", "all_claims_hold")

# Outcome classes, drawn in this order so that failures land on top of the (many) successes.
OUTCOMES = (
    ("holds", "Theorem 2 claims hold", "tab:green"),
    ("claim_failed", "a claim failed", "tab:orange"),
    ("run_failed", "run not ok (solver failure, divergence, ...)", "tab:red"),
)
MARKERS = {True: ("o", "inside assumptions"), False: ("x", "outside assumptions")}

# Histogram: (runs column, x label, config.checks key of its threshold).
HISTOGRAMS = (
    ("min_ud_norm", "min ||u_d|| [m/s²]", "min_ud_norm"),
    ("min_qtilde0", "min q̃0 [-]", "min_qtilde0"),
    ("decay_rate", "V decay rate [1/s]", "min_decay_rate"),
)


# ---------------------------------------------------------------------------------------------- input

def as_float_array(values, name):
    """JSON list -> float array; null becomes NaN. Raises pl.InputError on other types."""
    try:
        return np.array([math.nan if v is None else float(v) for v in values], dtype=float)
    except (TypeError, ValueError) as e:
        raise pl.InputError(f"runs.{name} must hold numbers or null ({e})") from e


def as_bool_array(values, name):
    """JSON list of booleans (null counts as false) -> bool array."""
    if not all(v is None or isinstance(v, bool) for v in values):
        raise pl.InputError(f"runs.{name} must hold booleans")
    return np.array([bool(v) for v in values], dtype=bool)


def read_report(path):
    """Load and validate the report; return (report dict, runs dict of numpy arrays)."""
    report = pl.load_json(path, "report")
    if report.get("schema") != SCHEMA:
        raise pl.InputError(f"{path}: schema is {report.get('schema')!r}, expected {SCHEMA!r}")
    runs = report.get("runs")
    if not isinstance(runs, dict):
        raise pl.InputError(f"{path}: no 'runs' table")
    needed = NUMERIC_COLUMNS + BOOL_COLUMNS + ("status",)
    missing = [c for c in needed if not isinstance(runs.get(c), list)]
    if missing:
        raise pl.InputError(f"{path}: runs table lacks column(s) {', '.join(missing)}")
    lengths = {c: len(runs[c]) for c in needed}
    if len(set(lengths.values())) != 1:
        raise pl.InputError(f"{path}: runs columns differ in length: {lengths}")
    if lengths["status"] == 0:
        raise pl.InputError(f"{path}: runs table is empty")
    table = {c: as_float_array(runs[c], c) for c in NUMERIC_COLUMNS}
    table.update({c: as_bool_array(runs[c], c) for c in BOOL_COLUMNS})
    # The outcome is judged on the claims of Theorem 2's statement when the report names them
    # (V's monotonicity is reported separately: it belongs to the continuous-time proof).
    if "theorem2_claims_hold" in runs:
        table["all_claims_hold"] = as_bool_array(runs["theorem2_claims_hold"], "theorem2_claims_hold")
    table["status"] = np.array([str(s) for s in runs["status"]])
    return report, table


def outcome_of(table):
    """Per-run outcome class name (see OUTCOMES): run_failed if status != ok, else holds / claim_failed."""
    ok = table["status"] == "ok"
    return np.where(~ok, "run_failed", np.where(table["all_claims_hold"], "holds", "claim_failed"))


def thresholds(report):
    """{checks key: value} of the numeric thresholds in report['config']['checks'] (empty if absent)."""
    config = report.get("config")
    checks = config.get("checks") if isinstance(config, dict) else None
    if not isinstance(checks, dict):
        return {}
    return {k: float(v) for k, v in checks.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)}


# --------------------------------------------------------------------------------------------- panels

def draw_histogram(ax, values, inside, xlabel, threshold):
    """Histogram of one per-run metric (finite values only), inside/outside the assumptions stacked,
    with the threshold as a red dashed line when known. The y axis counts runs."""
    finite = np.isfinite(values)
    ax.set_xlabel(xlabel, fontsize=SMALL + 1)
    ax.set_ylabel("runs", fontsize=SMALL + 1)
    ax.tick_params(labelsize=SMALL)
    ax.grid(True, alpha=0.3)
    if not finite.any():
        pl.no_data(ax, "no values")
        return
    lo, hi = np.min(values[finite]), np.max(values[finite])
    if threshold is not None:
        lo, hi = min(lo, threshold), max(hi, threshold)
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    n_bins = int(np.clip(2.0 * math.sqrt(finite.sum()), 5, 30))  # ~30 bins for 1000 runs, fewer for small studies
    bins = np.linspace(lo, hi, n_bins + 1)
    groups = [values[finite & inside], values[finite & ~inside]]
    ax.hist(groups, bins=bins, stacked=True, color=["tab:blue", "0.65"],
            label=[f"inside ({groups[0].size})", f"outside ({groups[1].size})"])
    if threshold is not None:
        ax.axvline(threshold, color="tab:red", ls="--", lw=1.5, label=f"threshold {threshold:g}")
    skipped = int((~finite).sum())
    if skipped:
        ax.set_title(f"{skipped} null/non-finite skipped", fontsize=SMALL, color="0.35")
    ax.legend(fontsize=SMALL - 1, loc="best")


def draw_outcome_map(ax, x, y, outcome, inside, xlabel, ylabel):
    """Scatter of the runs' initial conditions (x, y), coloured by outcome, marker by inside/outside the
    assumptions; failures drawn last (on top). Returns {(outcome, inside): count}."""
    counts = {}
    for order, (name, _, colour) in enumerate(OUTCOMES):
        for flag, (marker, _) in MARKERS.items():
            sel = (outcome == name) & (inside == flag)
            counts[(name, flag)] = int(sel.sum())
            if not sel.any():
                continue
            style = dict(color=colour, marker=marker, s=14 if name == "holds" else 22, zorder=2 + order,
                         alpha=0.55 if name == "holds" else 0.95, linewidths=1.0)
            if marker == "o":
                style["edgecolors"] = "none"
            ax.scatter(x[sel], y[sel], **style)
    ax.set_xlabel(xlabel, fontsize=SMALL + 1)
    ax.set_ylabel(ylabel, fontsize=SMALL + 1)
    ax.tick_params(labelsize=SMALL)
    ax.grid(True, alpha=0.3)
    return counts


def draw_legend(ax, counts):
    """Legend axis: one entry per outcome x inside/outside with its run count."""
    ax.axis("off")
    handles = []
    for name, label, colour in OUTCOMES:
        for flag, (marker, where) in MARKERS.items():
            handles.append(plt.Line2D([], [], ls="none", marker=marker, color=colour, markersize=6,
                                      label=f"{label}, {where}: {counts.get((name, flag), 0)}"))
    ax.legend(handles=handles, loc="center", ncol=3, fontsize=SMALL, frameon=False)


def title_of(report, table):
    """'Monte-Carlo study: n, seed; inside the assumptions: k runs, every claim holds in p%'."""
    m = table["status"].size
    n = report.get("n", m)
    seed = report.get("seed", "?")
    inside = table["inside_assumptions"]
    k = int(inside.sum())
    held = int((inside & table["all_claims_hold"] & (table["status"] == "ok")).sum())
    share = f"{held / k:.1%}" if k else "n/a"
    done = "" if report.get("complete", True) and m == n else f" (incomplete: {m} of {n} runs finished)"
    return (f"Monte-Carlo study: n = {n}, seed {seed}{done}\n"
            f"inside Theorem 2's assumptions: {k} runs, Theorem 2's claims hold in {share} of them ({held}/{k})")


def render(report, table):
    """Build the whole figure and return it."""
    fig = plt.figure(figsize=(11, 9), constrained_layout=True)
    grid = fig.add_gridspec(3, 6, height_ratios=[1.0, 1.45, 0.16])
    limits = thresholds(report)
    inside = table["inside_assumptions"]
    for i, (column, xlabel, key) in enumerate(HISTOGRAMS):
        draw_histogram(fig.add_subplot(grid[0, 2 * i:2 * i + 2]), table[column], inside, xlabel, limits.get(key))
    outcome = outcome_of(table)
    counts = draw_outcome_map(fig.add_subplot(grid[1, 0:3]), table["tilt0_deg"], table["body_rate0"], outcome,
                              inside, "initial tilt [deg]", "initial body-rate norm |ω| [rad/s]")
    draw_outcome_map(fig.add_subplot(grid[1, 3:6]), table["tilt0_deg"], table["speed0"], outcome, inside,
                     "initial tilt [deg]", "initial speed |v| [m/s]")
    draw_legend(fig.add_subplot(grid[2, :]), counts)
    fig.suptitle(title_of(report, table), fontsize=11)
    return fig


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog=PROG,
        description=f"Render a quadsim Monte-Carlo report ({SCHEMA}) as a PNG: histograms of min ||u_d||, "
                    "min q~0 and decay rate, and outcome maps over initial tilt x body rate and tilt x speed.",
        epilog="Exit codes: 0 written, 1 render/write failed, 2 usage or input error.")
    p.add_argument("report", metavar="REPORT", help="Monte-Carlo report JSON")
    p.add_argument("-o", "--output", metavar="FILE.png", help="PNG to write (default: REPORT with .png suffix)")
    p.add_argument("--dpi", type=pl.positive_int, default=80, help="resolution (default 80)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    try:
        report, table = read_report(args.report)
    except pl.InputError as e:
        pl.fail(PROG, str(e))
    output = args.output or os.path.splitext(args.report)[0] + ".png"
    try:
        pl.save_figure_atomically(render(report, table), output, args.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        pl.fail(PROG, f"cannot write {output}: {e}", pl.EXIT_RUNTIME)
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
