"""Shared pieces of quadsim's Python tools (tools/*.py, tools/stability_gate, tools/make_goldens).

Standard library only (tools that must not need numpy or matplotlib import it):

  InputError, EXIT_RUNTIME, EXIT_INPUT    a missing or invalid input, and the exit codes (1, 2)
  fail(prog, message, code, error=True)   'prog: error: message' on stderr, exit with `code`
  load_json(path, what)                   a JSON document, InputError naming the file otherwise
  check_schema(doc, path, schema)         the document's "schema" is `schema` (or starts with it)
  load_report(path, schema, what)         load_json + check_schema
  require_modules(prog, *names)           import numpy/matplotlib, or exit 2 with an install hint
  write_output(path, write, binary)       write a file safely (docs/outputs_paths.md): atomically
                                          beside a regular file (links followed), straight through
                                          to a device, FIFO or /dev/stdout, '-' = standard output
  write_text(path, text)                  write_output with `text` as the whole content
  check_output_path(prog, path, option)   exit 2 naming `option` when `path` cannot take a file
  say(text, output)                       print `text`, on stderr when `output` is standard output
"""
import importlib
import json
import os
import stat
import sys
import tempfile

EXIT_RUNTIME = 1
EXIT_INPUT = 2
MAX_LINKS = 40  # as the kernel's limit on a path's symlinks

# The Debian package that provides each module the tools need (tools/setup.sh installs them).
INSTALL_HINTS = {"numpy": "python3-numpy", "matplotlib": "python3-matplotlib"}


class InputError(Exception):
    """A missing or invalid input file; the tools report it and exit with EXIT_INPUT."""


class OutputError(OSError):
    """An output path that cannot take a file (a directory, a symlink loop)."""


def fail(prog, message, code=EXIT_INPUT, error=True):
    """Print 'prog: error: message' (without 'error: ' if error is False) on stderr and exit with `code`."""
    print(f"{prog}: {'error: ' if error else ''}{message}", file=sys.stderr)
    sys.exit(code)


def load_json(path, what="file", require_object=True, shown=None):
    """Read a JSON document from `path`; raise InputError, naming the file (as `shown`, default `path`)
    and what it should be (`what`: "report", "summary", ...), if it is missing, unreadable, not JSON
    or (with require_object) not a JSON object."""
    name = shown or path
    if not os.path.isfile(path):
        raise InputError(f"{name}: no such {what}" + (" (a directory)" if os.path.isdir(path) else ""))
    try:
        with open(path, "r", encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise InputError(f"{name}: cannot read: {e.strerror or e}") from None
    except json.JSONDecodeError as e:
        raise InputError(f"{name}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}") from None
    except ValueError as e:  # not UTF-8
        raise InputError(f"{name}: cannot read: {e}") from None
    if require_object and not isinstance(doc, dict):
        raise InputError(f"{name}: {what} is not a JSON object")
    return doc


def check_schema(doc, path, schema, prefix=False):
    """Raise InputError unless doc["schema"] is `schema` (with prefix=True: a string starting with it)."""
    got = doc.get("schema") if isinstance(doc, dict) else None
    ok = isinstance(got, str) and (got.startswith(schema) if prefix else got == schema)
    if not ok:
        raise InputError(f"{path}: schema is {got!r}, expected {schema + '...' if prefix else schema!r}")
    return doc


def load_report(path, schema, what="report"):
    """Read a quadsim report and check its schema; raise InputError naming the file otherwise."""
    return check_schema(load_json(path, what), path, schema)


def require_modules(prog, *names):
    """Import each module named (e.g. "numpy", "matplotlib"); a missing one exits 2 with an install hint."""
    mods = []
    for name in names:
        try:
            mods.append(importlib.import_module(name))
        except ImportError as e:
            pkg = INSTALL_HINTS.get(name.split(".")[0], name)
            fail(prog, f"this tool needs the Python module {name} ({e}); install it, e.g. "
                       f"`sudo apt-get install {pkg}` (tools/setup.sh does) or `pip install {name.split('.')[0]}`")
    return mods


# ------------------------------------------------------------------------------------------- output

def current_umask():
    """The process umask (os offers no way to read it without setting it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fd_dir_pid(directory):
    """PID of a resolved /proc/PID/fd or /proc/PID/task/TID/fd directory, else None."""
    parts = directory.split("/")
    if len(parts) == 4 and parts[1] == "proc" and parts[2].isdigit() and parts[3] == "fd":
        return int(parts[2])
    if (len(parts) == 6 and parts[1] == "proc" and parts[2].isdigit() and parts[3] == "task"
            and parts[4].isdigit() and parts[5] == "fd"):
        return int(parts[2])
    return None


def resolve_output(path):
    """How `path` is written, as (kind, target): ("fd", N) for '-' (N = 1) and this process' own
    /dev/stdout, /dev/fd/N, /proc/self/fd/N; ("stream", path) for a device, FIFO or other special
    file; ("replace", file) for a regular file or nothing yet (links followed; a link to a missing
    file names that file). Raises OutputError for a directory or a symlink loop."""
    if path == "-":
        return "fd", 1
    p = path
    for _ in range(MAX_LINKS + 1):
        parent = os.path.dirname(p) or "."
        directory = os.path.realpath(parent) if os.path.isdir(parent) else None
        full = os.path.join(directory, os.path.basename(p)) if directory else p
        pid = _fd_dir_pid(directory) if directory else None
        name = os.path.basename(p)
        if pid is not None and name.isdigit():
            return ("fd", int(name)) if pid == os.getpid() else ("stream", full)
        try:
            st = os.lstat(full)
        except OSError:
            return "replace", full
        if stat.S_ISLNK(st.st_mode):
            target = os.readlink(full)
            p = target if os.path.isabs(target) else os.path.join(directory or parent, target)
            continue
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{path}{'' if full == path else ' (-> ' + full + ')'} is a directory; give a file name")
        return ("replace" if stat.S_ISREG(st.st_mode) else "stream"), full
    raise OutputError(f"cannot write {path}: too many levels of symbolic links")


def writes_to_stdout(path):
    """True when a file written to `path` ends on this process' standard output."""
    try:
        return resolve_output(path) == ("fd", 1)
    except OSError:
        return False


def _write_fd(fd, write, binary):
    """`write(f)` on a file object over descriptor `fd`, which stays open."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()  # whatever was printed before comes first
    f = os.fdopen(os.dup(fd), "wb") if binary else os.fdopen(os.dup(fd), "w", encoding="utf-8")
    with f:
        write(f)


def _replace(target, write, binary, prefix):
    directory = os.path.dirname(target) or "."
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=directory)
    try:
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8")) as f:
            write(f)
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp alone makes it 0600
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_output(path, write, binary=False, prefix=".tmp-"):
    """Write `path` through `write(f)`, never replacing what is not a regular file.

    A regular file (or nothing yet; links are followed to their target, created if missing) is written
    atomically: a temporary beside the target (missing folders created), then os.replace, so a reader
    never sees a half-written file and any exception (re-raised) leaves the old file and no temporary.
    A device, FIFO or other special file is opened and written straight through (a FIFO waits for a
    reader); '-' and /dev/stdout-style paths write to the descriptor. Text mode is UTF-8.
    """
    kind, target = resolve_output(path)
    if kind == "fd":
        _write_fd(target, write, binary)
    elif kind == "stream":
        with open(target, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8"})) as f:
            write(f)
    else:
        _replace(target, write, binary, prefix)


def write_text(path, text, prefix=".tmp-"):
    """write_output with `text` as the whole content."""
    write_output(path, lambda f: f.write(text), prefix=prefix)


def check_output_path(prog, path, option="--output"):
    """Exit 2 ('prog: error: OPTION: ...') when `path` cannot take a file (a directory, a symlink loop)."""
    try:
        resolve_output(path)
    except OSError as e:
        fail(prog, f"{option}: {e}")


def say(text, output):
    """Print `text` on stdout, or on stderr when `output` (the file just written) is standard output."""
    print(text, file=sys.stderr if writes_to_stdout(output) else sys.stdout)
