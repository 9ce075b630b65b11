#!/usr/bin/python3
"""Render one quadsim flight (the output directory of `quadsim run CONFIG --output DIR`) as a PNG.

Reads DIR/trajectory.csv (required) and DIR/summary.json (optional: status, final errors, the Lyapunov
decay fit `lyapunov` and the Theorem-2 `claims`). Panels whose columns are absent or all NaN (e.g. V before
the certificate fills it, ||u_d|| for open-loop flights) are left out with a note on stderr.

Examples:
    tools/plot_run.py out/tilt30                     # all default panels -> out/tilt30/run.png
    tools/plot_run.py out/fig3a --panels velocity --output docs/fig3a.png --title "Fig. 3a"
    tools/plot_run.py out/fig3c --panels velocity,pitch --output docs/fig3c.png

Exit codes: 0 written, 1 rendering/writing failed, 2 usage error or missing/invalid input.
"""

import argparse
import math
import os
import sys
from collections import namedtuple

import numpy as np

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helper below
import _plotlib as pl  # noqa: E402
from _plotlib import plt  # noqa: E402

PROG = "plot_run.py"
XYZ_COLOURS = ("C0", "C1", "C2")
SMALL = 8  # legend font size


# ---------------------------------------------------------------------------------------------- input

def read_trajectory(path):
    """Read trajectory.csv into {column name: float array}. Raises pl.InputError if unusable."""
    if not os.path.isfile(path):
        raise pl.InputError(f"trajectory not found: {path}")
    try:
        with open(path, "r", encoding="utf-8") as f:
            header = f.readline().strip().split(",")
            values = np.loadtxt(f, delimiter=",", ndmin=2)
    except (OSError, ValueError) as e:
        raise pl.InputError(f"cannot parse {path}: {e}") from e
    if "t" not in header:
        raise pl.InputError(f"{path}: header has no 't' column")
    if values.size == 0:
        raise pl.InputError(f"{path}: no data rows")
    if values.shape[1] != len(header):
        raise pl.InputError(f"{path}: {values.shape[1]} values per row but {len(header)} header columns")
    return {name: values[:, i] for i, name in enumerate(header)}


def read_summary(path):
    """Read summary.json if it exists (else {}); a malformed file is an input error."""
    return pl.load_json(path, "summary") if os.path.exists(path) else {}


def has_data(data, columns):
    """True if at least one of `columns` exists and holds a finite value."""
    return any(c in data and np.isfinite(data[c]).any() for c in columns)


def plot_if_present(ax, data, column, **style):
    """Plot `column` against t if it exists and is not all NaN; return whether a line was drawn."""
    if not has_data(data, [column]):
        return False
    ax.plot(data["t"], data[column], **style)
    return True


def thrust_axis_pitch_deg(data):
    """Pitch of the thrust axis b3 = R(q) e_z about inertial y, atan2(b3x, b3z), unwrapped, in degrees.

    A 360 deg flip in pitch shows as a monotone sweep through +-360 instead of jumps at +-180.
    """
    qw, qx, qy, qz = (data[c] for c in ("qw", "qx", "qy", "qz"))
    b3x = 2.0 * (qx * qz + qw * qy)
    b3z = 1.0 - 2.0 * (qx * qx + qy * qy)
    return np.degrees(np.unwrap(np.arctan2(b3x, b3z)))


# --------------------------------------------------------------------------------------------- panels

def panel_position(ax, data, summary):
    """Position x, y, z [m] (solid) against the reference xd, yd, zd [m] (dashed)."""
    for axis, colour in zip("xyz", XYZ_COLOURS):
        plot_if_present(ax, data, axis, color=colour, label=axis)
        plot_if_present(ax, data, axis + "d", color=colour, ls="--", lw=1, label=axis + "d")
    ax.set_ylabel("position [m]")
    ax.set_title("Position vs reference")
    ax.legend(fontsize=SMALL, ncol=3, loc="best")


def panel_velocity(ax, data, summary):
    """Velocity vx, vy, vz [m/s] (solid) against the reference vxd, vyd, vzd [m/s] (dashed)."""
    for axis, colour in zip("xyz", XYZ_COLOURS):
        plot_if_present(ax, data, "v" + axis, color=colour, label="v" + axis)
        plot_if_present(ax, data, "v" + axis + "d", color=colour, ls="--", lw=1, label="v" + axis + "d")
    ax.set_ylabel("velocity [m/s]")
    ax.set_title("Velocity vs reference")
    ax.legend(fontsize=SMALL, ncol=3, loc="best")


def panel_attitude(ax, data, summary):
    """Attitude quaternion qw, qx, qy, qz [-] (left axis) and tilt of body z from inertial z [deg] (right)."""
    for c, colour in zip(("qw", "qx", "qy", "qz"), ("C0", "C1", "C2", "C3")):
        plot_if_present(ax, data, c, color=colour, label=c)
    ax.set_ylabel("quaternion [-]")
    ax.set_ylim(-1.05, 1.05)
    ax.set_title("Attitude")
    handles, labels = ax.get_legend_handles_labels()
    if has_data(data, ["tilt_deg"]):
        twin = ax.twinx()
        twin.plot(data["t"], data["tilt_deg"], color="k", ls=":", lw=1.5, label="tilt")
        twin.set_ylabel("tilt [deg]")
        twin.set_ylim(0.0, max(5.0, 1.05 * np.nanmax(data["tilt_deg"])))
        h2, l2 = twin.get_legend_handles_labels()
        handles, labels = handles + h2, labels + l2
    ax.legend(handles, labels, fontsize=SMALL, ncol=5, loc="best")


def panel_rates(ax, data, summary):
    """Body rates wx, wy, wz [rad/s]."""
    for c, colour in zip(("wx", "wy", "wz"), XYZ_COLOURS):
        plot_if_present(ax, data, c, color=colour, label=c)
    ax.set_ylabel("body rate [rad/s]")
    ax.set_title("Body rates")
    ax.legend(fontsize=SMALL, ncol=3, loc="best")


def panel_rotors(ax, data, summary):
    """Rotor speeds Omega_1..4 [rad/s]."""
    for i in range(1, 5):
        plot_if_present(ax, data, f"rotor{i}", color=f"C{i - 1}", lw=1, label=f"rotor {i}")
    ax.set_ylabel("rotor speed [rad/s]")
    ax.set_title("Rotor speeds")
    ax.legend(fontsize=SMALL, ncol=4, loc="best")


def panel_control(ax, data, summary):
    """Norm of the desired acceleration ||u_d|| [m/s^2] (left) and attitude-error scalar part q~0 [-] (right).

    Theorem 2 needs both bounded away from zero.
    """
    handles = []
    if has_data(data, ["ud_norm"]):
        handles += ax.plot(data["t"], data["ud_norm"], color="C0", label="||u_d||")
        ax.set_ylim(bottom=0.0)
    else:
        pl.no_data(ax, "||u_d|| not available (open-loop flight)")
    ax.set_ylabel("||u_d|| [m/s²]")
    ax.set_title("Desired acceleration and q̃0")
    if has_data(data, ["qtilde0"]):
        twin = ax.twinx()
        handles += twin.plot(data["t"], data["qtilde0"], color="C3", label="q̃0")
        twin.set_ylabel("q̃0 [-]")
        twin.set_ylim(-1.05, 1.05)
        twin.axhline(0.0, color="C3", lw=0.5, ls=":")
    ax.legend(handles=handles, fontsize=SMALL, loc="best")


def panel_lyapunov(ax, data, summary):
    """Lyapunov function V [-] on a log axis, with the fitted decay V = exp(intercept - rate t) if present."""
    t, v = data["t"], data["V"]
    keep = np.isfinite(v) & (v > 0)
    ax.semilogy(t[keep], v[keep], color="C0", label="V")
    fit = summary.get("lyapunov") if isinstance(summary, dict) else None
    line = fitted_decay(fit)
    if line is not None:
        tf, vf, label = line
        ax.semilogy(tf, vf, color="C3", ls="--", lw=1.5, label=label)
    ax.set_ylabel("V [-]")
    ax.set_title("Lyapunov function")
    ax.legend(fontsize=SMALL, loc="best")


def fitted_decay(fit):
    """(t, V, label) of the fitted line from summary['lyapunov'], or None if the fit is absent/incomplete."""
    if not isinstance(fit, dict):
        return None
    try:
        rate, intercept = float(fit["decay_rate"]), float(fit["intercept"])
        t0, t1 = float(fit["fit_t_start"]), float(fit["fit_t_end"])
    except (KeyError, TypeError, ValueError):
        return None
    if not all(math.isfinite(x) for x in (rate, intercept, t0, t1)) or t1 <= t0:
        return None
    tf = np.linspace(t0, t1, 50)
    label = f"fit: rate {rate:.3g} 1/s"
    r2 = fit.get("r_squared")
    if isinstance(r2, (int, float)) and math.isfinite(r2):
        label += f", R² {r2:.3f}"
    return tf, np.exp(intercept - rate * tf), label


def panel_pitch(ax, data, summary):
    """Tilt angle [deg] and the unwrapped pitch of the thrust axis atan2(b3x, b3z) [deg] (Fig. 3c style)."""
    ax.plot(data["t"], thrust_axis_pitch_deg(data), color="C0", label="thrust-axis pitch (unwrapped)")
    plot_if_present(ax, data, "tilt_deg", color="k", ls=":", lw=1.5, label="tilt")
    ax.set_ylabel("angle [deg]")
    ax.set_title("Pitch of the thrust axis and tilt")
    ax.legend(fontsize=SMALL, loc="best")


def panel_summary(ax, data, summary):
    """Text panel: run status, final errors and the Theorem-2 claim verdicts from summary.json."""
    ax.axis("off")
    ax.set_title("Summary")
    ax.text(0.02, 0.98, "\n".join(summary_lines(summary)), transform=ax.transAxes, va="top", ha="left",
            family="monospace", fontsize=SMALL)


def summary_lines(summary):
    """Lines of text for panel_summary."""
    lines = [f"status: {summary.get('status', '?')}"]
    if summary.get("message"):
        lines.append(f"message: {str(summary['message'])[:60]}")
    final = summary.get("final") or {}
    for key, unit in (("position_error", "m"), ("velocity_error", "m/s"), ("attitude_error_deg", "deg")):
        if isinstance(final.get(key), (int, float)):
            lines.append(f"final {key}: {final[key]:.3g} {unit}")
    fit = summary.get("lyapunov")
    if isinstance(fit, dict) and isinstance(fit.get("decay_rate"), (int, float)):
        lines.append(f"V decay rate: {fit['decay_rate']:.3g} 1/s")
    claims = summary.get("claims")
    if isinstance(claims, dict) and claims:
        lines.append("claims:")
        for name, c in claims.items():
            if not isinstance(c, dict):  # all_hold, theorem2_verdict, theorem2_claims: summarised below
                continue
            if name == "theorem2_assumptions":
                status = c.get("status", {True: "inside", False: "outside"}.get(c.get("holds"), "?"))
                why = c.get("failed", []) + [f"{u} unknown" for u in c.get("unknown", [])]
                lines.append(f"  {name}: {status}" + (f" ({', '.join(why)})" if why else ""))
                continue
            verdict = {True: "holds", False: "FAILS", None: "not judged"}.get(c.get("holds"), "?")
            detail = ""
            if isinstance(c.get("value"), (int, float)) and isinstance(c.get("threshold"), (int, float)):
                detail = f" ({c['value']:.3g} vs {c['threshold']:.3g})"
            if c.get("reason") and c.get("holds") is None:
                detail += f": {c['reason'][:30]}"
            lines.append(f"  {name}: {verdict}{detail}")
        if isinstance(claims.get("theorem2_verdict"), str):
            lines.append(f"Theorem 2 on this flight: {claims['theorem2_verdict']}")
    return lines


Panel = namedtuple("Panel", "draw columns")

# Name -> (drawing function, columns of which at least one must hold data). Order = default layout order.
PANELS = {
    "position": Panel(panel_position, ["x", "y", "z"]),
    "velocity": Panel(panel_velocity, ["vx", "vy", "vz"]),
    "attitude": Panel(panel_attitude, ["qw", "qx", "qy", "qz", "tilt_deg"]),
    "rates": Panel(panel_rates, ["wx", "wy", "wz"]),
    "rotors": Panel(panel_rotors, ["rotor1", "rotor2", "rotor3", "rotor4"]),
    "control": Panel(panel_control, ["ud_norm", "qtilde0"]),
    "lyapunov": Panel(panel_lyapunov, ["V"]),
    "pitch": Panel(panel_pitch, []),  # needs all of qw..qz; checked in available_panels
    "summary": Panel(panel_summary, []),
}
DEFAULT_PANELS = ["position", "velocity", "attitude", "rates", "rotors", "control", "lyapunov", "summary"]


def available_panels(names, data, summary):
    """The subset of `names` that has something to draw; notes each dropped panel on stderr."""
    keep = []
    for name in names:
        if name == "pitch":
            ok = all(has_data(data, [c]) for c in ("qw", "qx", "qy", "qz"))
        elif name == "summary":
            ok = bool(summary)
        else:
            ok = has_data(data, PANELS[name].columns)
        if ok:
            keep.append(name)
        else:
            print(f"{PROG}: note: panel '{name}' skipped (no data)", file=sys.stderr)
    return keep


# --------------------------------------------------------------------------------------------- figure

def layout(n):
    """(rows, cols, figsize) for n panels: one column up to 3 panels, else two columns."""
    cols = 1 if n <= 3 else 2
    rows = math.ceil(n / cols)
    width = 8.0 if cols == 1 else 11.0
    height = min(9.0, 0.9 + 2.3 * rows) if cols == 2 else 0.9 + 2.6 * rows
    return rows, cols, (width, height)


def render(data, summary, panel_names, title):
    """Build the figure with the given panels (already filtered for data) and return it."""
    rows, cols, figsize = layout(len(panel_names))
    fig, axes = plt.subplots(rows, cols, figsize=figsize, squeeze=False, constrained_layout=True)
    flat = list(axes.flat)  # filled row by row
    for ax in flat[len(panel_names):]:
        ax.set_visible(False)
    time_axes = []
    for ax, name in zip(flat, panel_names):
        ax.grid(True, alpha=0.3)
        PANELS[name].draw(ax, data, summary)
        if name != "summary":
            ax.set_xlim(data["t"][0], data["t"][-1])
            time_axes.append(ax)
    for ax in time_axes:
        ax.set_xlabel("t [s]", fontsize=SMALL)
        ax.tick_params(labelsize=SMALL)
    fig.suptitle(title)
    return fig


def default_title(directory, summary):
    """'<directory name> (status)'."""
    name = os.path.basename(os.path.normpath(os.path.abspath(directory)))
    status = summary.get("status")
    return f"{name} ({status})" if status else name


def parse_panels(text):
    """argparse type for --panels: comma-separated names from PANELS, order kept."""
    names = [s.strip() for s in text.split(",") if s.strip()]
    bad = [n for n in names if n not in PANELS]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown panel(s) {','.join(bad) or '(none)'}; choose from {','.join(PANELS)}")
    return names


def parse_args(argv):
    panels = "\n".join(f"  {k:9s} {v.draw.__doc__.splitlines()[0]}" for k, v in PANELS.items())
    p = argparse.ArgumentParser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Render one quadsim flight (DIR/trajectory.csv, DIR/summary.json) as a PNG.",
        epilog=f"panels:\n{panels}\n\nexit codes: 0 written, 1 render/write failed, 2 usage or input error.")
    p.add_argument("directory", metavar="DIR", help="output directory of 'quadsim run CONFIG --output DIR'")
    p.add_argument("-o", "--output", metavar="FILE.png", help="PNG to write (default DIR/run.png)")
    p.add_argument("--title", help="figure title (default: directory name and run status)")
    p.add_argument("--dpi", type=pl.positive_int, default=80, help="resolution (default 80)")
    p.add_argument("--panels", type=parse_panels, default=DEFAULT_PANELS, metavar="LIST",
                   help="comma-separated subset, in order, e.g. velocity,pitch "
                        f"(default {','.join(DEFAULT_PANELS)})")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    try:
        if not os.path.isdir(args.directory):
            raise pl.InputError(f"not a directory: {args.directory}")
        data = read_trajectory(os.path.join(args.directory, "trajectory.csv"))
        summary = read_summary(os.path.join(args.directory, "summary.json"))
    except pl.InputError as e:
        pl.fail(PROG, str(e))
    panels = available_panels(args.panels, data, summary)
    if not panels:
        pl.fail(PROG, "none of the requested panels has data")
    output = args.output or os.path.join(args.directory, "run.png")
    try:
        fig = render(data, summary, panels, args.title or default_title(args.directory, summary))
        pl.save_figure_atomically(fig, output, args.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        pl.fail(PROG, f"cannot write {output}: {e}", pl.EXIT_RUNTIME)
    print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
