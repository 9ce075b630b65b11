"""Shared helpers for the quadsim plotting tools (tools/plot_*.py).

Only the Python standard library, numpy and matplotlib (Agg backend, no display) are used.

Exit codes used by the tools:
    0  the PNG was written
    1  runtime failure while rendering or writing the PNG
    2  usage error or missing/invalid input (argparse errors also exit 2)
"""

import json
import os
import sys

import _atomic

import matplotlib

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

EXIT_RUNTIME = 1
EXIT_INPUT = 2


class InputError(Exception):
    """A missing or invalid input file; the tools report it and exit with EXIT_INPUT."""


def fail(prog, message, code=EXIT_INPUT):
    """Print 'prog: error: message' on stderr and exit with `code`."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    sys.exit(code)


def load_json(path, what):
    """Read a JSON object from `path`; raise InputError naming `what` if it is missing or malformed."""
    if not os.path.isfile(path):
        raise InputError(f"{what} not found: {path}")
    try:
        with open(path, "r", encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"cannot read {what} {path}: {e}") from e
    if not isinstance(doc, dict):
        raise InputError(f"{what} {path} is not a JSON object")
    return doc


def load_report(path, schema):
    """Read a quadsim report and check its schema; raise InputError naming the file otherwise."""
    doc = load_json(path, "report")
    if doc.get("schema") != schema:
        raise InputError(f"{path}: schema is {doc.get('schema')!r}, expected {schema!r}")
    return doc


def save_figure_atomically(fig, path, dpi):
    """Save `fig` as PNG to `path`: write a temporary file in the same directory, then os.replace it.

    A reader therefore never sees a half-written PNG, and a failed render leaves any previous file intact.
    """
    try:
        _atomic.replace_atomically(path, lambda f: fig.savefig(f, format="png", dpi=dpi), binary=True, prefix=".plot-")
    finally:
        plt.close(fig)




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
