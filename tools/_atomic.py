"""Atomic output files for quadsim's Python tools (the C++ side's io/output.hpp, in Python).

replace_atomically(path, write) hands `write` a file object for a temporary file in path's directory,
then renames it over `path` (os.replace). A reader never sees a half-written file, and a failure leaves
any previous file as it was and no temporary behind. The file gets the usual permissions (0666 less the
umask; mkstemp alone makes it 0600). Standard library only: tools that must not need matplotlib use it.
"""
import os
import tempfile


def current_umask():
    """The process umask (os offers no way to read it without setting it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def replace_atomically(path, write, binary=False, prefix=".tmp-"):
    """Write `path` through `write(f)` on a temporary file beside it, then rename it over `path`.

    The directory is created if missing. Text mode is UTF-8. Any exception from `write` (or the rename)
    removes the temporary and propagates.
    """
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=directory)
    try:
        with (os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8")) as f:
            write(f)
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_text_atomically(path, text, prefix=".tmp-"):
    """replace_atomically with `text` as the whole content."""
    replace_atomically(path, lambda f: f.write(text), prefix=prefix)
