"""Shared helpers for the quadsim plotting tools (tools/plot_*.py).

Only the Python standard library, numpy and matplotlib (Agg backend, no display) are used; loading,
failing and writing come from _common (one module for every tool). A missing matplotlib exits 2 with
an install hint, not a traceback.

Exit codes used by the tools:
    0  the PNG was written
    1  runtime failure while rendering or writing the PNG
    2  usage error, missing/invalid input, or numpy/matplotlib missing (argparse errors also exit 2)
"""

import io
import os
import sys

import _common
from _common import EXIT_INPUT, EXIT_RUNTIME, InputError, fail, load_json, load_report  # noqa: F401 (re-exported)

matplotlib, = _common.require_modules(os.path.basename(sys.argv[0]) or "plot", "matplotlib")
matplotlib.use("Agg")  # headless: never try to open a window
import matplotlib.pyplot as plt  # noqa: E402  (must follow matplotlib.use)

DEFAULT_DPI = 120  # with the font sizes below, text stays readable when the PNG is shown at its natural size

# Readable text at DEFAULT_DPI; legends are semi-opaque so a curve behind one stays visible.
plt.rcParams.update({
    "font.size": 10.5,
    "axes.titlesize": 11.5,
    "axes.labelsize": 10.5,
    "xtick.labelsize": 9.5,
    "ytick.labelsize": 9.5,
    "legend.fontsize": 9,
    "legend.framealpha": 0.8,
    "figure.titlesize": 13,
})


def save_figure_atomically(fig, path, dpi):
    """Render `fig` as PNG and write it to `path` by _common.write_output: atomically beside a regular file
    (a temporary in the same directory, then os.replace; links followed), straight through to a device,
    FIFO or /dev/stdout, and to standard output for '-'.

    The PNG is rendered in memory first, so a failed render writes nothing and leaves any previous file intact.
    """
    try:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    _common.write_output(path, lambda f: f.write(buf.getvalue()), binary=True, prefix=".plot-")


def positive_int(text):
    """argparse type: an integer >= 1 (used for --dpi)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"not a positive integer: {text}")
    return value


positive_int.__name__ = "positive integer"  # argparse uses the name in its error message


def no_data(ax, message):
    """Mark an axis that has nothing to show with a centred grey note."""
    ax.text(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center", color="0.4", fontsize=10)


def legend_outside(ax, handles=None, labels=None, offset=0.0, **kw):
    """Legend to the right of `ax`, outside the plot area, so it never covers a curve.

    `offset` [inches] moves it further right, past a twin axis' tick labels and label.
    """
    width_in = ax.get_figure().get_figwidth() * ax.get_position().width
    offset = offset / width_in if width_in > 0 else 0.0
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    if labels is None:
        labels = [h.get_label() for h in handles]
    return ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01 + offset, 1.0), borderaxespad=0.0,
                     **kw)
