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

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__ when importing the helpers below
import _common  # noqa: E402

PROG = "plot_run.py"
np, = _common.require_modules(PROG, "numpy")  # missing: exit 2 with an install hint
import _plotlib as pl  # noqa: E402
from _plotlib import plt  # noqa: E402

XYZ_COLOURS = ("C0", "C1", "C2")
SMALL = 9  # legend and summary font size
TWIN_OFFSET = 0.6  # legend offset past a twin y axis' ticks and label [inches]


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

def plot_against_reference(ax, data, columns, what):
    """Plot each column (solid) and its reference column + 'd' (dashed, only if it holds data: a flight without
    the paper's law, e.g. open loop, writes NaN there). Sets the title to say whether a reference was drawn."""
    drawn = 0
    for c, colour in zip(columns, XYZ_COLOURS):
        plot_if_present(ax, data, c, color=colour, label=c)
        drawn += plot_if_present(ax, data, c + "d", color=colour, ls="--", lw=1.2, label=c + "d (ref)")
    ax.set_title(f"{what} vs reference" if drawn else f"{what} (no reference: open-loop flight)")
    pl.legend_outside(ax)


def panel_position(ax, data, summary):
    """Position x, y, z [m] (solid) against the reference xd, yd, zd [m] (dashed, if the controller has one)."""
    plot_against_reference(ax, data, ("x", "y", "z"), "Position")
    ax.set_ylabel("position [m]")


def panel_velocity(ax, data, summary):
    """Velocity vx, vy, vz [m/s] (solid) against the reference vxd, vyd, vzd [m/s] (dashed, if any)."""
    plot_against_reference(ax, data, ("vx", "vy", "vz"), "Velocity")
    ax.set_ylabel("velocity [m/s]")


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
        pl.legend_outside(ax, handles, labels, offset=TWIN_OFFSET)
    else:
        pl.legend_outside(ax, handles, labels)


def panel_rates(ax, data, summary):
    """Body rates wx, wy, wz [rad/s]."""
    for c, colour in zip(("wx", "wy", "wz"), XYZ_COLOURS):
        plot_if_present(ax, data, c, color=colour, label=c)
    ax.set_ylabel("body rate [rad/s]")
    ax.set_title("Body rates")
    pl.legend_outside(ax)


def panel_rotors(ax, data, summary):
    """Rotor speeds Omega_1..4 [rad/s]."""
    for i in range(1, 5):
        plot_if_present(ax, data, f"rotor{i}", color=f"C{i - 1}", lw=1, label=f"rotor {i}")
    ax.set_ylabel("rotor speed [rad/s]")
    ax.set_title("Rotor speeds")
    pl.legend_outside(ax)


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
    offset = 0.0
    if has_data(data, ["qtilde0"]):
        twin = ax.twinx()
        handles += twin.plot(data["t"], data["qtilde0"], color="C3", label="q̃0")
        twin.set_ylabel("q̃0 [-]")
        twin.set_ylim(-1.05, 1.05)
        twin.axhline(0.0, color="C3", lw=0.5, ls=":")
        offset = TWIN_OFFSET
    pl.legend_outside(ax, handles, offset=offset)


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
    pl.legend_outside(ax)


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
    ax.plot(data["t"], thrust_axis_pitch_deg(data), color="C0", label="thrust-axis\npitch\n(unwrapped)")
    plot_if_present(ax, data, "tilt_deg", color="k", ls=":", lw=1.5, label="tilt")
    ax.set_ylabel("angle [deg]")
    ax.set_title("Pitch of the thrust axis and tilt")
    pl.legend_outside(ax)


def panel_summary(ax, data, summary):
    """Text panel: run status, final errors and the Theorem-2 claim verdicts from summary.json."""
    ax.axis("off")
    ax.set_title("Summary")
    ax.text(0.0, 1.0, "\n".join(summary_lines(summary)), transform=ax.transAxes, va="top", ha="left",
            family="monospace", fontsize=SMALL - 0.5)


def yes_no(value):
    """'yes' / 'no' for a bool, 'not recorded' otherwise (never a bare '?')."""
    return {True: "yes", False: "no"}.get(value, "not recorded") if isinstance(value, bool) else "not recorded"


def shorten(text, width):
    """`text` cut to `width` characters, with an ellipsis when cut."""
    text = str(text)
    return text if len(text) <= width else text[:width - 1] + "…"


def fmt(x):
    return f"{x:.3g}" if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else "n/a"


def claim_line(name, c):
    """'  name: holds (value vs threshold)' for one claim dict of summary['claims']."""
    holds = c.get("holds")
    verdict = {True: "holds", False: "FAILS", None: "not judged"}.get(holds) if holds in (True, False, None) else None
    if verdict is None or "holds" not in c:
        verdict = str(c.get("verdict") or "not judged").replace("_", " ")
    detail = ""
    if isinstance(c.get("value"), (int, float)) and isinstance(c.get("threshold"), (int, float)):
        detail = f" ({fmt(c['value'])} vs {fmt(c['threshold'])})"
    if c.get("reason") and holds is not True:
        detail += ": " + shorten(c["reason"], 58)
    return f"  {name}: {verdict}{detail}"


def assumption_lines(a):
    """Lines for summary['claims']['theorem2_assumptions']: status and which assumptions fail / are unknown."""
    status = a.get("status")
    if status not in ("inside", "outside", "unknown"):
        status = {True: "inside", False: "outside"}.get(a.get("holds"), "unknown")
    lines = [f"Theorem 2 assumptions: {status}"]
    failed = [str(x) for x in a.get("failed", []) if x] if isinstance(a.get("failed"), list) else []
    unknown = [str(x) for x in a.get("unknown", []) if x] if isinstance(a.get("unknown"), list) else []
    if failed:
        lines.append(f"  not met: {', '.join(failed)}")
    if unknown:
        lines.append(f"  unknown: {', '.join(unknown)}")
    if isinstance(a.get("value"), (int, float)) or isinstance(a.get("threshold"), (int, float)):
        within = {True: "within", False: "ABOVE", None: "not judged"}.get(a.get("omega_tilde0_within_bound"),
                                                                          "not judged")
        lines.append(f"  ||w~(0)|| {fmt(a.get('value'))} vs bound {fmt(a.get('threshold'))}: {within}")
    if a.get("reason"):
        lines.append(f"  ({shorten(a['reason'], 60)})")
    return lines


def summary_lines(summary):
    """Lines of text for panel_summary. Nothing unknown is shown as '?': absent values say so."""
    lines = [f"status: {summary.get('status') or 'not recorded'}"]
    if summary.get("message"):
        lines.append(f"message: {shorten(summary['message'], 60)}")
    final = summary.get("final") or {}
    for key, unit in (("position_error", "m"), ("velocity_error", "m/s"), ("attitude_error_deg", "deg")):
        if isinstance(final.get(key), (int, float)):
            lines.append(f"final {key}: {final[key]:.3g} {unit}")
    fit = summary.get("lyapunov")
    if isinstance(fit, dict) and isinstance(fit.get("decay_rate"), (int, float)):
        lines.append(f"V decay rate: {fit['decay_rate']:.3g} 1/s")
    claims = summary.get("claims")
    if not (isinstance(claims, dict) and claims):
        return lines
    if isinstance(claims.get("theorem2_assumptions"), dict):
        lines += assumption_lines(claims["theorem2_assumptions"])
    per_claim = {k: v for k, v in claims.items() if isinstance(v, dict) and k != "theorem2_assumptions"}
    names = claims.get("theorem2_claims")
    theorem2 = [n for n in names if n in per_claim] if isinstance(names, list) else list(per_claim)
    others = [n for n in per_claim if n not in theorem2]
    verdict = claims.get("theorem2_verdict")
    head = "Theorem 2 claims" + (f" (verdict: {str(verdict).replace('_', ' ')})" if isinstance(verdict, str) else "")
    lines.append(head + ":")
    lines += [claim_line(n, per_claim[n]) for n in theorem2]
    if others:
        lines.append("other checks (not in the verdict):")
        lines += [claim_line(n, per_claim[n]) for n in others]
    if "theorem2_claims_hold" in claims or "all_hold" in claims:
        lines.append(f"Theorem 2 claims hold: {yes_no(claims.get('theorem2_claims_hold'))}; "
                     f"all checks hold: {yes_no(claims.get('all_hold'))}")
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
    """(rows, cols, figsize) for n panels: one column up to 3 panels, else two columns.

    The width leaves room for the legends, which sit to the right of each panel.
    """
    cols = 1 if n <= 3 else 2
    rows = math.ceil(n / cols)
    width = 10.0 if cols == 1 else 15.0
    height = 1.0 + 2.8 * rows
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
        ax.set_xlabel("t [s]")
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
    p.add_argument("--dpi", type=pl.positive_int, default=pl.DEFAULT_DPI,
                   help=f"resolution (default {pl.DEFAULT_DPI})")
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
    _common.check_output_path(PROG, output)
    try:
        fig = render(data, summary, panels, args.title or default_title(args.directory, summary))
        pl.save_figure_atomically(fig, output, args.dpi)
    except (OSError, ValueError, RuntimeError) as e:
        pl.fail(PROG, f"cannot write {output}: {e}", pl.EXIT_RUNTIME)
    _common.say(f"wrote {output}", output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
