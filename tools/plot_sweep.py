#!/usr/bin/python3
"""A quadsim sweep report (schema quadsim.sweep/1) as a picture: for one swept key, each generic claim's
fraction holding and the fraction of runs whose status is ok against the value, with their exact 95 %
Clopper-Pearson intervals as error bars (log x axis when the values span more than a decade); for two keys,
a heat map of the fraction recovered (--z: or status ok, no claim of the statement failing, or inside the
assumptions), with the 50 % contour of the fraction inside Theorem 2's assumptions (where the theorem
certifies the starts) and the gain condition's boundary when the points carry a certificate; --mark puts a
star at given values (e.g. the paper's gains).

    build/quadsim sweep --vary 'controller.rate_hz=[20,25,30,40,50,100,400]' -n 500 -o out/sweep_rate.json
    tools/plot_sweep.py out/sweep_rate.json -o docs/img/sweep_rate.png
    build/quadsim region -n 100 -o out/region.json
    tools/plot_sweep.py out/region.json --z statement -o docs/img/region.png
"""
import argparse
import math
import sys

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helpers below
import _common  # noqa: E402
import _plotlib as pl  # noqa: E402  (headless matplotlib; a missing one exits 2 with an install hint)
from _plotlib import plt  # noqa: E402


def series(points, get):
    """(fraction, lower error, upper error) per point of `get(report) -> (fraction, [lo, hi])`."""
    f, lo, hi = [], [], []
    for p in points:
        frac, (a, b) = get(p["report"])
        f.append(100 * frac)
        lo.append(100 * (frac - a))
        hi.append(100 * (b - frac))
    return f, [lo, hi]


def generic(name):
    def get(r):
        c = r["generic_claims"]["claims"][name]
        return c["fraction"], c["interval_95"]["fraction"]
    return get


def status_ok(r):
    f = r["failures"]
    n = sum(v for k, v in f.items() if isinstance(v, int))
    return f["ok"] / n, f["interval_95"]["ok"]


def render_1d(rep):
    key = rep["axes"][0]["key"]
    xs = [p["values"][0] for p in rep["points"]]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for label, get, m in (("status ok", status_ok, "s"), ("recovered", generic("recovered"), "o"),
                          ("tracking_error_bounded", generic("tracking_error_bounded"), "^")):
        y, err = series(rep["points"], get)
        ax.errorbar(xs, y, yerr=err, marker=m, capsize=3, label=label)
    if min(xs) > 0 and max(xs) / min(xs) > 10:
        ax.set_xscale("log")
    ax.set_xlabel(key)
    ax.set_ylabel("runs [%] (95 % Clopper-Pearson)")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    n = rep["points"][0]["report"]["n"]
    ax.set_title(f"{rep['source']}: {n} runs per point, common random numbers", fontsize=10)
    fig.tight_layout()
    return fig


def is_log(vals):
    """A geometric axis (log:a:b:k): every value > 0, constant ratios, not constant steps."""
    if len(vals) < 3 or not all(isinstance(v, (int, float)) and v > 0 for v in vals):
        return False
    ratios = [b / a for a, b in zip(vals, vals[1:])]
    steps = [b - a for a, b in zip(vals, vals[1:])]
    same = lambda xs: max(xs) - min(xs) <= 1e-6 * max(abs(x) for x in xs)  # noqa: E731
    return same(ratios) and not same(steps)


def cell_edges(vals):
    """Cell edges around numeric values (midpoints, geometric on a log axis; the ends mirrored)."""
    if len(vals) == 1:
        return [vals[0] - 0.5, vals[0] + 0.5]
    if is_log(vals):
        mids = [(a * b) ** 0.5 for a, b in zip(vals, vals[1:])]
        return [vals[0] ** 2 / mids[0]] + mids + [vals[-1] ** 2 / mids[-1]]
    mids = [(a + b) / 2 for a, b in zip(vals, vals[1:])]
    return [2 * vals[0] - mids[0]] + mids + [2 * vals[-1] - mids[-1]]


Z_CHOICES = {
    "recovered": ("recovered [%]", lambda r: r["generic_claims"]["claims"]["recovered"]["fraction"]),
    "status_ok": ("status ok [%]", lambda r: status_ok(r)[0]),
    "statement": ("no claim of the statement fails [%]",
                  lambda r: 1 - r["starts"]["statement_fails"] / r["starts"]["runs"]),
    "inside": ("inside the assumptions (certified) [%]", lambda r: r["starts"]["inside"] / r["starts"]["runs"]),
}


def claim_not_failing(name):
    """The fraction of a cell's runs in which the claim NAME does not fail."""
    def get(r):
        c = r["claims"][name]
        return 1 - c["fails_all"] / c["total"] if c["total"] else None
    return f"{name} does not fail [%]", get


def render_2d(rep, z="recovered", marks=(), inside_claim=None):
    ax0, ax1 = rep["axes"]
    xs, ys = ax0["values"], ax1["values"]
    nx, ny = len(xs), len(ys)
    numeric = all(isinstance(v, (int, float)) for v in xs + ys)
    label, get = claim_not_failing(z[6:]) if z.startswith("claim:") else Z_CHOICES[z]
    grid = [[float("nan")] * nx for _ in range(ny)]
    inside = [[float("nan")] * nx for _ in range(ny)]
    gain = [[float("nan")] * nx for _ in range(ny)]
    for p in rep["points"]:
        k = p.get("index", rep["points"].index(p))
        i, j = k // ny, k % ny
        v = get(p["report"])
        grid[j][i] = float("nan") if v is None else 100 * v
        st = p["report"].get("starts")
        if inside_claim:  # one claim's own assumptions (e.g. Lee's Prop. 1: Psi(0) < 2 and its e_Omega bound)
            c = p["report"]["claims"][inside_claim]
            inside[j][i] = 100 * c["inside"] / c["total"] if c["total"] else float("nan")
        elif st and st["runs"]:
            inside[j][i] = 100 * st["inside"] / st["runs"]
        cert = p["report"].get("certificate")
        if cert is not None and isinstance(cert.get("gain_ratio"), (int, float)) and cert["gain_ratio"] > 0:
            gain[j][i] = math.log10(cert["gain_ratio"])  # the condition holds where ratio > 1: level 0
    fig, ax = plt.subplots(figsize=(7.5, 5))
    if numeric:
        im = ax.pcolormesh(cell_edges(xs), cell_edges(ys), grid, vmin=0, vmax=100, cmap="viridis", shading="flat")
        cx, cy = xs, ys
        if is_log(xs):
            ax.set_xscale("log")
        if is_log(ys):
            ax.set_yscale("log")
        # A region sweep: Theorem 2's certified bound on ||w~(0)|| per tilt (the cells' median), against
        # ||w(0)|| on the y axis (for a hover reference w_r(0) = 0, so ||w~(0)|| = ||w(0)||).
        if ax0["key"] == "start.tilt_deg" and ax1["key"] == "start.body_rate":
            bounds = []
            for i in range(nx):
                col = [p for p in rep["points"] if p.get("index", -1) // ny == i]
                med = [p["report"]["starts"]["omega_tilde0_bound"].get("median") for p in col if "starts" in p["report"]]
                med = [m for m in med if m is not None and m > 0]
                bounds.append(sorted(med)[len(med) // 2] if med else float("nan"))
            if any(b == b for b in bounds):
                ax.plot(xs, bounds, "w--", linewidth=2, label="Theorem 2's certified bound on ||w~(0)||")
                ax.legend(loc="upper right", fontsize=8)
    else:
        im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0, vmax=100, cmap="viridis")
        ax.set_xticks(range(nx), [str(v) for v in xs])
        ax.set_yticks(range(ny), [str(v) for v in ys])
        cx, cy = list(range(nx)), list(range(ny))
    has_gain = nx > 1 and ny > 1 and any(v < 0 for row in gain for v in row) and any(v > 0 for row in gain for v in row)
    # Where the gain condition of Theorem 2 holds (certify's ratio > 1): its boundary.
    if has_gain:
        draw_level(ax, cx, cy, gain, 0.0, numeric, "r--", "gain condition boundary (certified above)")
    # Otherwise, where Theorem 2 certifies the starts: the 50 % contour of the fraction inside its
    # assumptions (a start is inside when ||w~(0)|| is within the certified bound and the gains pass).
    elif z != "inside" and nx > 1 and ny > 1 and any(v == v for row in inside for v in row) and \
            any(v < 100 for row in inside for v in row if v == v):
        draw_level(ax, cx, cy, inside, 50.0, numeric, "w-",
                   f"certified: 50 % of the cell inside {inside_claim + chr(39) + 's' if inside_claim else 'the'} assumptions")
    for m in marks:
        x, y, name = m
        ax.plot([x], [y], marker="*", markersize=14, color="orange", markeredgecolor="black")
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(6, 6), fontsize=9, color="white")
    ax.set_xlabel(ax0["key"])
    ax.set_ylabel(ax1["key"])
    fig.colorbar(im, ax=ax, label=label)
    n = rep["points"][0]["report"]["n"]
    ax.set_title(f"{rep['source']}: {n} runs per cell, common random numbers", fontsize=10)
    fig.tight_layout()
    return fig


def draw_level(ax, xs, ys, grid, level, numeric, style, label):
    """The contour grid == level, interpolated in the axes' own coordinates (log10 of a log axis, so that a
    product law such as lambda_u * k_q = const comes out straight), drawn on ax with a legend entry."""
    fx = math.log10 if numeric and is_log(xs) else (lambda v: v)
    fy = math.log10 if numeric and is_log(ys) else (lambda v: v)
    gx = (lambda v: 10 ** v) if fx is math.log10 else (lambda v: v)
    gy = (lambda v: 10 ** v) if fy is math.log10 else (lambda v: v)
    scratch = plt.figure()
    cs = scratch.gca().contour([fx(v) for v in xs], [fy(v) for v in ys], grid, levels=[level])
    segments = cs.allsegs[0]
    plt.close(scratch)
    for k, seg in enumerate(segments):
        ax.plot([gx(p[0]) for p in seg], [gy(p[1]) for p in seg], style, linewidth=2, label=label if k == 0 else None)
    if segments:
        ax.legend(loc="upper right", fontsize=8)


def parse_mark(text):
    """X,Y[,LABEL] as a point to mark on a 2-D picture."""
    parts = text.split(",", 2)
    try:
        x, y = float(parts[0]), float(parts[1])
    except (ValueError, IndexError):
        raise argparse.ArgumentTypeError(f"--mark must be X,Y[,LABEL] (got {text!r})")
    return x, y, parts[2] if len(parts) > 2 else ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report", help="a quadsim.sweep/1 report")
    ap.add_argument("--output", "-o", default="sweep.png", help="image file (default sweep.png; - for stdout)")
    ap.add_argument("--dpi", type=pl.positive_int, default=110)
    ap.add_argument("--z", default="recovered",
                    help="2-D: what the colour shows: " + ", ".join(sorted(Z_CHOICES)) + " or claim:NAME (the runs "
                         "not failing that claim); statement and inside need per-point starts (quadsim region)")
    ap.add_argument("--inside-claim", metavar="NAME",
                    help="2-D: draw the certified contour of this claim's own assumptions instead of the statement's "
                         "(e.g. attitude_error_bounded: Lee's Prop. 1)")
    ap.add_argument("--mark", type=parse_mark, action="append", default=[],
                    help="2-D: mark X,Y[,LABEL] (repeatable), e.g. the paper's gains")
    a = ap.parse_args()
    if a.z not in Z_CHOICES and not a.z.startswith("claim:"):
        ap.error(f"--z: {a.z!r} is none of {', '.join(sorted(Z_CHOICES))}, claim:NAME")
    _common.check_output_path("plot_sweep", a.output)
    try:
        rep = pl.load_report(a.report, "quadsim.sweep/1")
    except pl.InputError as e:
        _common.fail("plot_sweep", str(e), error=False)
    try:
        fig = render_1d(rep) if len(rep["axes"]) == 1 else render_2d(rep, a.z, a.mark, a.inside_claim)
    except (KeyError, IndexError, TypeError, ValueError, ZeroDivisionError) as e:
        _common.fail("plot_sweep", f"{a.report}: malformed quadsim.sweep/1 report ({type(e).__name__}: {e})", error=False)
    try:
        pl.save_figure_atomically(fig, a.output, a.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        _common.fail("plot_sweep", f"cannot write {a.output}: {e}", _common.EXIT_RUNTIME, error=False)
    _common.say(f"wrote {a.output}", a.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
