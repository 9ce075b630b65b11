#!/usr/bin/python3
"""Render a quadsim Monte-Carlo report (schema "quadsim.montecarlo/2") as a PNG.

Top row: histograms of the per-run minimum ||u_d|| [m/s^2], 1 - minimum q~0 [-] (log axis, so the tail of runs
whose q~0 dips shows next to the many runs with min q~0 ~ 1) and fitted Lyapunov decay rate [1/s] (null values
skipped; runs inside / outside Theorem 2's assumptions stacked; the thresholds of report["config"]["checks"] marked).
Bottom row: the outcome of every run over initial tilt angle x initial rate error ||w~(0)|| (with the certified
bound omega_tilde0_bound of each run drawn as a curve over tilt) and over initial tilt angle x initial speed --
where a reader sees the region in which the claims hold.

Examples:
    tools/plot_montecarlo.py out/mc/report.json                  # -> out/mc/report.png
    tools/plot_montecarlo.py out/mc/report.json --output docs/montecarlo.png --dpi 120

Exit codes: 0 written, 1 rendering/writing failed, 2 usage error or missing/invalid input.
"""

import argparse
import math
import os
import sys

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helpers below
import _common  # noqa: E402

PROG = "plot_montecarlo.py"
np, = _common.require_modules(PROG, "numpy")  # missing: exit 2 with an install hint
import _plotlib as pl  # noqa: E402
from _plotlib import plt  # noqa: E402

SCHEMA = "quadsim.montecarlo/2"
SMALL = 9

NUMERIC_COLUMNS = ("tilt0_deg", "body_rate0", "speed0", "min_ud_norm", "min_qtilde0", "decay_rate")
BOOL_COLUMNS = ("inside_assumptions", "all_claims_hold")
# Optional columns (older reports lack them): ||w~(0)|| [rad/s] and its certified bound (null where none).
OPTIONAL_NUMERIC = ("omega_tilde0", "omega_tilde0_bound")
QTILDE_FLOOR = 1e-12  # 1 - min q~0 below this (q~0 stayed at 1 to rounding) is drawn in the first bin

# Outcome classes, drawn in this order so that failures land on top of the (many) successes.
OUTCOMES = (
    ("holds", "Theorem 2 claims hold", "tab:green"),
    ("not_judged", "a claim not judged, none failed", "tab:purple"),
    ("claim_failed", "a claim failed", "tab:orange"),
    ("run_failed", "run not ok (solver failure, divergence, ...)", "tab:red"),
)
# Marker per runs.assumptions value ("inside" / "outside" / "unknown").
MARKERS = {"inside": ("o", "inside assumptions"), "outside": ("x", "outside assumptions"),
           "unknown": ("^", "assumptions unknown")}

# Histogram: (runs column, x label, config.checks key of its threshold).
HISTOGRAMS = (
    ("min_ud_norm", "min ||u_d|| [m/s²]", "min_ud_norm"),
    ("min_qtilde0", "1 − min q̃0 [-] (log axis)", "min_qtilde0"),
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
    report = pl.load_report(path, SCHEMA)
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
    m = lengths["status"]
    for c in OPTIONAL_NUMERIC:
        if c in runs:
            if not isinstance(runs[c], list) or len(runs[c]) != m:
                raise pl.InputError(f"{path}: runs.{c} must be a list of {m} numbers or null")
            table[c] = as_float_array(runs[c], c)
    # inside / outside / unknown; a report without the column only knows inside or not
    if isinstance(runs.get("assumptions"), list) and len(runs["assumptions"]) == m:
        table["assumptions"] = np.array([a if a in MARKERS else "unknown" for a in runs["assumptions"]])
    else:
        table["assumptions"] = np.where(table["inside_assumptions"], "inside", "outside")
    # Per-claim outcomes of Theorem 2's claims (true / false / null = not judged), when the report has them.
    names = (report.get("verdict") or {}).get("theorem2_claims") if isinstance(report.get("verdict"), dict) else None
    if isinstance(names, list):
        cols = [runs.get("claim_" + str(n)) for n in names]
        if cols and all(isinstance(c, list) and len(c) == m for c in cols):
            if not all(v is None or isinstance(v, bool) for c in cols for v in c):
                raise pl.InputError(f"{path}: runs.claim_* must hold true, false or null")
            table["claim_failed"] = np.array([any(c[i] is False for c in cols) for i in range(m)])
            table["claim_not_judged"] = np.array([any(c[i] is None for c in cols) for i in range(m)])
    # The outcome is judged on the claims of Theorem 2's statement when the report names them
    # (V's monotonicity is reported separately: it belongs to the continuous-time proof).
    if "theorem2_claims_hold" in runs:
        table["all_claims_hold"] = as_bool_array(runs["theorem2_claims_hold"], "theorem2_claims_hold")
    table["status"] = np.array([str(s) for s in runs["status"]])
    return report, table


def outcome_of(table):
    """Per-run outcome class name (see OUTCOMES): run_failed if status != ok; else claim_failed if a Theorem 2
    claim failed, not_judged if none failed but one was not judged, holds otherwise. Reports without the
    per-claim columns fall back to the run's theorem2_claims_hold / all_claims_hold flag."""
    ok = table["status"] == "ok"
    if "claim_failed" in table:
        judged = np.where(table["claim_failed"], "claim_failed",
                          np.where(table["claim_not_judged"], "not_judged", "holds"))
    else:
        judged = np.where(table["all_claims_hold"], "holds", "claim_failed")
    return np.where(~ok, "run_failed", judged)


def thresholds(report):
    """{checks key: value} of the numeric thresholds in report['config']['checks'] (empty if absent)."""
    config = report.get("config")
    checks = config.get("checks") if isinstance(config, dict) else None
    if not isinstance(checks, dict):
        return {}
    return {k: float(v) for k, v in checks.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)}


# --------------------------------------------------------------------------------------------- panels

def draw_histogram(ax, values, inside, xlabel, threshold, log_tail=False):
    """Histogram of one per-run metric (finite values only), inside/outside the assumptions stacked,
    with the threshold as a red dashed line when known. The y axis counts runs.

    With log_tail the histogram is of 1 - value on a log x axis (log-spaced bins): for min q~0, whose values
    crowd at 1, this shows the tail of runs that came near q~0 = 0 (threshold drawn at 1 - threshold)."""
    finite = np.isfinite(values)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("runs")
    ax.grid(True, alpha=0.3)
    if not finite.any():
        pl.no_data(ax, "no values")
        return
    if log_tail:
        values = np.clip(1.0 - values, QTILDE_FLOOR, None)
        threshold = None if threshold is None else 1.0 - threshold
    lo, hi = np.min(values[finite]), np.max(values[finite])
    if threshold is not None:
        lo, hi = min(lo, threshold), max(hi, threshold)
    n_bins = int(np.clip(2.0 * math.sqrt(finite.sum()), 5, 30))  # ~30 bins for 1000 runs, fewer for small studies
    if log_tail:
        lo_e, hi_e = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
        if hi_e <= lo_e:
            hi_e = lo_e + 1
        bins = np.logspace(lo_e, hi_e, n_bins + 1)
        ax.set_xscale("log")
    else:
        if hi <= lo:
            lo, hi = lo - 0.5, hi + 0.5
        bins = np.linspace(lo, hi, n_bins + 1)
    groups = [values[finite & inside], values[finite & ~inside]]
    ax.hist(groups, bins=bins, stacked=True, color=["tab:blue", "0.65"],
            label=[f"inside ({groups[0].size})", f"not inside ({groups[1].size})"])
    if threshold is not None:
        shown = f"1 − {1.0 - threshold:g}" if log_tail else f"{threshold:g}"
        ax.axvline(threshold, color="tab:red", ls="--", lw=1.5, label=f"threshold {shown}")
    notes = []
    skipped = int((~finite).sum())
    if skipped:
        notes.append(f"{skipped} null skipped")
    if log_tail:
        at_floor = int((finite & (values <= QTILDE_FLOOR)).sum())
        if at_floor:
            notes.append(f"{at_floor} at ≤ {QTILDE_FLOOR:g}")
        ax.set_yscale("log")
        ax.set_ylabel("runs (log)")
    if notes:
        ax.set_title("; ".join(notes), fontsize=SMALL, color="0.35")
    ax.legend(loc="best")


def draw_outcome_map(ax, x, y, outcome, assumptions, xlabel, ylabel):
    """Scatter of the runs' initial conditions (x, y), coloured by outcome, marker by inside/outside/unknown
    assumptions; failures drawn last (on top). Returns {(outcome, assumptions): count}."""
    counts = {}
    for order, (name, _, colour) in enumerate(OUTCOMES):
        for flag, (marker, _) in MARKERS.items():
            sel = (outcome == name) & (assumptions == flag) & np.isfinite(x) & np.isfinite(y)
            counts[(name, flag)] = int(sel.sum())
            if not sel.any():
                continue
            style = dict(color=colour, marker=marker, s=14 if name == "holds" else 24, zorder=2 + order,
                         alpha=0.55 if name == "holds" else 0.95, linewidths=1.0)
            if marker != "x":
                style["edgecolors"] = "none"
            ax.scatter(x[sel], y[sel], **style)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return counts


def draw_bound_curve(ax, tilt, bound):
    """The certified bound on ||w~(0)|| of each run (runs.omega_tilde0_bound), sorted by initial tilt, as a curve;
    runs where it is null (no bound certified) are skipped. Returns whether anything was drawn."""
    keep = np.isfinite(tilt) & np.isfinite(bound)
    if not keep.any():
        return False
    order = np.argsort(tilt[keep], kind="stable")
    dense = keep.sum() > 500  # many runs: a thin line behind the markers, so no run is hidden
    ax.plot(tilt[keep][order], bound[keep][order], color="k", lw=0.6 if dense else 1.4, alpha=0.7 if dense else 1.0,
            zorder=1.5,
            label=f"certified bound on ||ω̃(0)|| ({int(keep.sum())} runs)")
    ax.legend(loc="upper right", framealpha=0.85)
    return True


def draw_legend(ax, counts):
    """Legend axis: one entry per outcome x inside/outside with its run count."""
    ax.axis("off")
    handles = []
    for name, label, colour in OUTCOMES:
        for flag, (marker, where) in MARKERS.items():
            count = counts.get((name, flag), 0)
            if count == 0 and flag == "unknown":
                continue  # most studies have no unknown runs: keep the legend short
            handles.append(plt.Line2D([], [], ls="none", marker=marker, color=colour, markersize=7,
                                      label=f"{label}, {where}: {count}"))
    ax.legend(handles=handles, loc="center", ncol=3, frameon=False)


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
    fig = plt.figure(figsize=(14, 11), constrained_layout=True)
    grid = fig.add_gridspec(3, 6, height_ratios=[1.0, 1.5, 0.22])
    limits = thresholds(report)
    inside = table["inside_assumptions"]
    for i, (column, xlabel, key) in enumerate(HISTOGRAMS):
        draw_histogram(fig.add_subplot(grid[0, 2 * i:2 * i + 2]), table[column], inside, xlabel, limits.get(key),
                       log_tail=(column == "min_qtilde0"))
    outcome = outcome_of(table)
    assumptions = table["assumptions"]
    rate_ax = fig.add_subplot(grid[1, 0:3])
    if "omega_tilde0" in table:
        counts = draw_outcome_map(rate_ax, table["tilt0_deg"], table["omega_tilde0"], outcome, assumptions,
                                  "initial tilt [deg]", "initial rate error ||ω̃(0)|| [rad/s]")
        if "omega_tilde0_bound" in table:
            draw_bound_curve(rate_ax, table["tilt0_deg"], table["omega_tilde0_bound"])
    else:  # older report: only the body-rate norm is known
        counts = draw_outcome_map(rate_ax, table["tilt0_deg"], table["body_rate0"], outcome, assumptions,
                                  "initial tilt [deg]", "initial body-rate norm |ω| [rad/s] (no ω̃(0) in report)")
    draw_outcome_map(fig.add_subplot(grid[1, 3:6]), table["tilt0_deg"], table["speed0"], outcome, assumptions,
                     "initial tilt [deg]", "initial speed |v| [m/s]")
    draw_legend(fig.add_subplot(grid[2, :]), counts)
    fig.suptitle(title_of(report, table))
    return fig


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog=PROG,
        description=f"Render a quadsim Monte-Carlo report ({SCHEMA}) as a PNG: histograms of min ||u_d||, "
                    "1 - min q~0 (log) and decay rate, and outcome maps over initial tilt x ||w~(0)|| (with the "
                    "certified bound) and tilt x speed.",
        epilog="Exit codes: 0 written, 1 render/write failed, 2 usage or input error.")
    p.add_argument("report", metavar="REPORT", help="Monte-Carlo report JSON")
    p.add_argument("-o", "--output", metavar="FILE.png", help="PNG to write (default: REPORT with .png suffix)")
    p.add_argument("--dpi", type=pl.positive_int, default=pl.DEFAULT_DPI,
                   help=f"resolution (default {pl.DEFAULT_DPI})")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    try:
        report, table = read_report(args.report)
    except pl.InputError as e:
        pl.fail(PROG, str(e))
    output = args.output or os.path.splitext(args.report)[0] + ".png"
    _common.check_output_path(PROG, output)
    try:
        pl.save_figure_atomically(render(report, table), output, args.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        pl.fail(PROG, f"cannot write {output}: {e}", pl.EXIT_RUNTIME)
    _common.say(f"wrote {output}", output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
