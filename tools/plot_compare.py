#!/usr/bin/python3
"""Recovery fraction against initial tilt, one curve per configuration, from a quadsim compare report
(schema quadsim.compare/1); with a second panel of the recovery-time distribution per configuration.

    tools/plot_compare.py out/compare.json --output docs/img/compare.png
"""
import argparse
import sys

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helpers below
import _common  # noqa: E402
import _plotlib as pl  # noqa: E402  (headless matplotlib; a missing one exits 2 with an install hint)
from _plotlib import plt  # noqa: E402


def render(rep):
    """The figure of a compare report: recovery fraction by tilt bin, and recovery times."""
    plt.rcParams.update({"font.size": 11})
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [3, 2]})
    markers = "osD^vP*X"
    names = []
    times = []
    for k, e in enumerate(rep["configurations"]):
        mids, frac = [], []
        for b in e["recovered_by_tilt"]:
            if b["runs"]:
                mids.append(0.5 * (b["tilt_deg"][0] + b["tilt_deg"][1]))
                frac.append(100.0 * b["fraction"])
        ax1.plot(mids, frac, marker=markers[k % len(markers)], label=f'{e["name"]} ({100 * e["recovered_fraction"]:.1f} %)')
        names.append(e["name"])
        times.append([t for t in e["runs"]["recovery_time"] if t is not None])
    ax1.set_xlabel("initial tilt [deg] (bin centre)")
    ax1.set_ylabel("recovered within the flight [%]")
    ax1.set_xlim(0, 180)
    ax1.set_ylim(-3, 103)
    ax1.grid(alpha=0.3)
    ax1.legend(loc="lower left", fontsize=9, framealpha=0.9)
    c = rep["criteria"]
    ax1.set_title(f'{rep["n"]} sampled starts (seed {rep["seed"]}); recovered: |x-x_r| <= {c["position"]} m, '
                  f'tilt <= {c["tilt_deg"]} deg', fontsize=10)
    ax2.boxplot([t if t else [float("nan")] for t in times], labels=names, showfliers=False)
    ax2.set_ylabel("recovery time of the recovered runs [s]")
    ax2.grid(alpha=0.3, axis="y")
    ax2.tick_params(axis="x", labelrotation=20)
    fig.tight_layout()
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report", help="a quadsim.compare/1 report")
    ap.add_argument("--output", "-o", default="compare.png", help="image file (default compare.png)")
    ap.add_argument("--dpi", type=int, default=110)
    a = ap.parse_args()
    _common.check_output_path("plot_compare", a.output)
    try:
        rep = pl.load_report(a.report, "quadsim.compare/1")
    except pl.InputError as e:
        _common.fail("plot_compare", str(e), error=False)
    try:
        fig = render(rep)
    except (KeyError, IndexError, TypeError, ValueError) as e:
        # A report of the right schema with a missing or mistyped field: name it, write nothing.
        _common.fail("plot_compare", f"{a.report}: malformed quadsim.compare/1 report ({type(e).__name__}: {e})",
                     error=False)
    try:
        pl.save_figure_atomically(fig, a.output, a.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        _common.fail("plot_compare", f"cannot write {a.output}: {e}", _common.EXIT_RUNTIME, error=False)
    _common.say(f"wrote {a.output}", a.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
