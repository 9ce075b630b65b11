"""quadsim from Python: the same library as the command line (docs/python.md).

    import quadsim
    s = quadsim.run("configs/tilt30_recovery.json")      # summary dict + trajectory arrays
    cfg = quadsim.default_config(); cfg["montecarlo"]["n"] = 200
    r = quadsim.montecarlo(cfg, threads=2)
    r["runs"]["min_ud_norm"]                              # a NumPy array per per-run column
    quadsim.certify("tilt30_recovery")                    # a shipped config by name

A config is a path, a shipped config's NAME, or a dict holding a config document as a file would (start
from default_config(), the default study). Every config is validated by the command line's reader; a bad one raises
quadsim.ConfigError (a ValueError) naming the field. Flying releases the GIL; Ctrl-C stops a study
between flights and raises KeyboardInterrupt.
"""
import json
import os
import tempfile

import numpy as np

from . import _quadsim
from ._quadsim import ConfigError

__all__ = ["run", "montecarlo", "merge", "certify", "sweep", "falsify", "margin", "command", "default_config",
           "ConfigError", "CommandError", "config_dir"]


def default_config():
    """The default study's config document as a dict (= configs/montecarlo_default.json), to edit and pass."""
    return json.loads(_quadsim.default_config_text())


def config_dir():
    """The shipped configs: $QUADSIM_CONFIG_DIR, else the configs/ of the source tree this was built from."""
    from ._paths import SOURCE_DIR
    return os.environ.get("QUADSIM_CONFIG_DIR") or os.path.join(SOURCE_DIR, "configs")


def _config(config):
    """(text, is_path, source) of a config given as a dict, a path or a shipped NAME."""
    if isinstance(config, dict):
        return json.dumps(config), False, "<dict>"
    if not isinstance(config, (str, os.PathLike)):
        raise TypeError(f"config must be a dict, a path or a shipped config's name (got {type(config).__name__})")
    path = os.fspath(config)
    if not os.path.exists(path):
        for candidate in (os.path.join(config_dir(), path), os.path.join(config_dir(), path + ".json")):
            if os.path.isfile(candidate):
                path = candidate
                break
    return path, True, path


def run(config):
    """Fly one configuration: {"summary": dict, "trajectory": {column: array}, "units": {column: unit}}."""
    text, is_path, source = _config(config)
    summary, names, units, data, rows = _quadsim.run(text, is_path, source)
    table = np.frombuffer(data, dtype=np.float64).reshape(rows, len(names)) if rows else np.zeros((0, len(names)))
    return {"summary": json.loads(summary),
            "trajectory": {n: table[:, i].copy() for i, n in enumerate(names)},
            "units": dict(zip(names, units))}


def _columns(runs):
    """The report's per-run table (columns of JSON values) as NumPy arrays; a DataFrame when pandas is there."""
    out = {}
    for name, values in runs.items():
        if all(isinstance(v, (int, float)) or v is None for v in values) and not all(isinstance(v, bool) for v in values):
            out[name] = np.array([np.nan if v is None else v for v in values], dtype=float)
        else:
            out[name] = np.array(values, dtype=object)
    try:
        import pandas
        return pandas.DataFrame(out)
    except ImportError:
        return out


def _check_study_options(n, seed, shard, refine_rate, refine_max):
    """ValueError naming the first bad option."""
    if n is not None and (not isinstance(n, int) or isinstance(n, bool) or n < 1):
        raise ValueError(f"n must be a positive integer (got {n!r})")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= 1 << 62):
        raise ValueError(f"seed must be an integer in [0, 2^62] (got {seed!r})")
    if shard is not None and (not isinstance(shard, tuple) or len(shard) != 2
                              or not all(isinstance(v, int) for v in shard) or not 0 <= shard[0] < shard[1]):
        raise ValueError(f"shard must be (k, m) with 0 <= k < m, k 0-based (got {shard!r})")
    if not isinstance(refine_rate, int) or not 0 <= refine_rate <= 6:
        raise ValueError(f"refine_rate must be an integer in [0, 6] (got {refine_rate!r})")
    if not isinstance(refine_max, int) or not 1 <= refine_max <= 100000:
        raise ValueError(f"refine_max must be an integer in [1, 100000] (got {refine_max!r})")


def _study_text(config, n=None, seed=None, threads=0, shard=None, refine_rate=3, refine_max=20):
    """(report JSON text, complete) of a study or of shard (k, m) of it, as the command line's."""
    _check_study_options(n, seed, shard, refine_rate, refine_max)
    text, is_path, source = _config(default_config() if config is None else config)
    k, m = shard if shard is not None else (0, 1)
    return _quadsim.montecarlo(text, is_path, source, -1 if n is None else n, -1 if seed is None else seed,
                               int(threads), k, m, refine_rate, refine_max)


class Report(dict):
    """A report dict with its "runs" as arrays; `text` keeps the report's JSON exactly (merge() reads it)."""
    text = None


def _report(text):
    rep = Report(json.loads(text))
    rep.text = text
    rep["runs"] = _columns(rep.get("runs", {}))
    return rep


def montecarlo(config=None, n=None, seed=None, threads=0, shard=None, refine_rate=3, refine_max=20):
    """A Monte-Carlo study: the report dict (as `quadsim montecarlo` writes it, without provenance), its
    "runs" table as NumPy arrays (a pandas DataFrame when pandas is installed). config None: the default
    study. threads 0: every core; the report does not depend on it. shard (k, m): only slice k (0-based)
    of m, as `--shard k+1/m`, for merge(). refine_rate, refine_max: `--refine-rate`, `--refine-max`."""
    text, _complete = _study_text(config, n, seed, threads, shard, refine_rate, refine_max)
    return _report(text)


def merge(reports):
    """Shard reports of one study (as montecarlo(shard=...) returns them, or report files' paths) into the
    report one study would give, as `quadsim merge`; raises ConfigError when they do not belong together.
    A missing shard leaves the report marked complete=False with "missing_shards"."""
    texts = []
    for r in reports:
        if isinstance(r, Report) and r.text is not None:
            texts.append(r.text)  # exact: the arrays of "runs" are a view of it
        elif isinstance(r, dict):
            texts.append(json.dumps(r))  # a report as json.load read it
        elif isinstance(r, (str, os.PathLike)):
            with open(os.fspath(r)) as f:
                texts.append(f.read())
        else:
            raise TypeError(f"merge takes reports (dicts) or report files' paths (got {type(r).__name__})")
    return _report(_quadsim.merge(texts))


def certify(config):
    """The Lyapunov certificate of a Kang configuration (as `quadsim certify` writes it)."""
    return json.loads(_quadsim.certify(*_config(config)))


class CommandError(RuntimeError):
    """A command line run in-process (command, sweep, falsify, margin) exited with an error (exit 1):
    `code` its exit code."""

    def __init__(self, message, code):
        super().__init__(message)
        self.code = code


def command(*args):
    """`quadsim ARGS...` run in this process, by the command line's own code (the GIL released, Ctrl-C
    stops it as in a shell: its partial report is written, then KeyboardInterrupt): its exit code.
    A bad option or config raises ConfigError naming it; what the command prints goes to this process's
    stdout and stderr (file descriptors 1 and 2)."""
    words = [os.fspath(a) if isinstance(a, os.PathLike) else a for a in args]
    if not all(isinstance(w, str) for w in words):
        raise TypeError("command takes strings (the words of a quadsim command line)")
    return _quadsim.command(words)


def _options(options):
    """keyword options as command-line words: inside_only=True -> --inside-only; vary=[a, b] -> --vary a
    --vary b; a value None is left out."""
    words = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is None or value is False:
            continue
        if value is True:
            words.append(flag)
        elif isinstance(value, (list, tuple)):
            for v in value:
                words += [flag, str(v)]
        else:
            words += [flag, str(value)]
    return words


def _config_words(config, config_file):
    """The config as command-line words: a path or shipped name as it is, a dict written to config_file."""
    if config is None:
        return []
    if isinstance(config, dict):
        with open(config_file, "w") as f:
            json.dump(config, f)
        return ["-c", config_file]
    text, _is_path, _source = _config(config)
    return ["-c", text]


def _report_command(name, config, options, ok_codes):
    """Runs `quadsim NAME -c CONFIG OPTIONS -q -o OUTPUT` in-process and returns the report it wrote. With
    output=FILE in options the report stays there (its replay commands name it) and a dict config is kept
    beside it as FILE.config.json; else both live in a temporary folder, removed on return."""
    output = options.pop("output", None)
    with tempfile.TemporaryDirectory(prefix="quadsim_") as folder:
        out = os.fspath(output) if output is not None else os.path.join(folder, "report.json")
        config_file = out + ".config.json" if output is not None else os.path.join(folder, "config.json")
        code = command(name, *_config_words(config, config_file), *_options(options), "-q", "-o", out)
        if code == 2:  # a usage error CLI11 found (the reader's errors raise ConfigError themselves)
            raise ConfigError(f"quadsim {name}: a bad option (its message is on stderr)")
        if code not in ok_codes or not os.path.isfile(out):
            raise CommandError(f"quadsim {name} exited {code} (its message is on stderr)", code)
        with open(out) as f:
            return json.load(f)


def sweep(config=None, vary=(), **options):
    """`quadsim sweep`: the same study at every point of a grid over one or two keys (docs/sweep.md), the
    report dict. vary: "KEY=SPEC" strings (or a dict {KEY: SPEC}); options as the command line's, by
    name: n=200, seed=3, threads=2, shard="1/4", set=["controller.k_q=2"], output="sweep.json" (keep the
    report, and a dict config beside it, so that its replay commands work; else they name a removed
    temporary file)."""
    if isinstance(vary, dict):
        vary = [f"{k}={v}" for k, v in vary.items()]
    elif isinstance(vary, str):
        vary = [vary]
    return _report_command("sweep", config, {"vary": list(vary), **options}, (0,))


def falsify(config=None, claim="ud_bounded_away_from_zero", **options):
    """`quadsim falsify`: the search for the flight that minimises a claim's margin (docs/falsify.md), the
    report dict (exit 0 no violation, 3 one found: both return). Options by name: budget=500, seed=1,
    method="default", inside_only=True, threads=2."""
    return _report_command("falsify", config, {"claim": claim, **options}, (0, 3))


def margin(config=None, vary=None, claim="status", **options):
    """`quadsim margin`: the critical value of one key for a claim, with confidence (docs/margin.md), the
    report dict (a refusal such as no_crossing is a report too). vary: "KEY=a:b"; options by name."""
    if vary is None:
        raise ValueError('margin needs vary="KEY=a:b"')
    return _report_command("margin", config, {"vary": vary, "claim": claim, **options}, (0, 3))
