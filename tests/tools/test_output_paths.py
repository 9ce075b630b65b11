#!/usr/bin/python3
"""The Python tools' output paths (docs/outputs_paths.md) and their shared module tools/_common.py.

    test_output_paths.py TOOLS_DIR QUADSIM

Each check prints "ok" or "FAIL" with what it saw; the exit code is the number of failures (0 = all
passed). Checks run in a fresh temporary folder. A character device is tested on a fresh private twin
of /dev/null per check (mknod, as root), so that a tool that still replaced it replaces only the twin;
the real /dev/null is written only when every check before passed (a tool that replaced it would
replace a system file: as root, without mknod, the device checks are skipped). Checks:

  - _common.write_text to a FIFO (read by a thread), a symlink (target written, link kept), a symlink
    to a missing target in a missing folder (target created), a char device (still one afterwards),
    '-' and /dev/stdout (standard output of a child), a directory (OutputError, nothing written), a
    regular file (replaced, no temporary left);
  - fuzz_dict.py --output and plot_montecarlo.py --output with a FIFO, a symlink, '-', the device, and
    a directory (exit 2 naming --output);
  - plot_run.py and plot_compare.py with `import numpy` / `import matplotlib` made to fail by a
    PYTHONPATH shim: exit 2, an install hint, no traceback;
  - every tool that loads JSON or writes files imports _common, and none keeps its own loader.
"""
import os
import stat
import subprocess
import sys
import tempfile
import threading

TOOLS = os.path.abspath(sys.argv[1])
QUADSIM = sys.argv[2]
PY = "/usr/bin/python3"
failures = 0


def check(ok, what, detail=""):
    global failures
    print(f"{'ok  ' if ok else 'FAIL'} {what}" + (f": {detail}" if detail and not ok else ""))
    if not ok:
        failures += 1


def run(args, **kw):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", **kw.pop("env", {}))
    return subprocess.run(args, capture_output=True, env=env, **kw)


def read_fifo_in_thread(path, sink):
    def reader():
        with open(path, "rb") as f:
            sink.append(f.read())
    t = threading.Thread(target=reader, daemon=True)
    t.start()
    return t


def char_device(d, tag):
    """A fresh private twin of /dev/null for one check (mknod, as root). Without mknod: /dev/null itself
    when not root (which cannot be replaced then), else None (the check is skipped: root could replace it)."""
    twin = os.path.join(d, "null_twin_" + tag)
    try:
        os.mknod(twin, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        return twin
    except OSError:
        return "/dev/null" if os.geteuid() != 0 else None


def is_chr(p):
    return stat.S_ISCHR(os.stat(p).st_mode)


def common_checks(d):
    sys.path.insert(0, TOOLS)
    try:
        import _common
    except ImportError as e:
        check(False, "tools/_common.py imports", str(e))
        return
    fifo = os.path.join(d, "fifo")
    os.mkfifo(fifo)
    got = []
    t = read_fifo_in_thread(fifo, got)
    _common.write_text(fifo, "through the fifo\n")
    t.join(10)
    check(got == [b"through the fifo\n"] and stat.S_ISFIFO(os.lstat(fifo).st_mode),
          "write_text to a FIFO writes through it and leaves the FIFO", repr(got))

    target = os.path.join(d, "target.json")
    with open(target, "w") as f:
        f.write("old\n")
    link = os.path.join(d, "link.json")
    os.symlink("target.json", link)
    _common.write_text(link, "new\n")
    check(os.path.islink(link) and open(target).read() == "new\n",
          "write_text to a symlink writes its target and keeps the link")

    dangling = os.path.join(d, "dangling.json")
    os.symlink(os.path.join(d, "sub", "made.json"), dangling)
    _common.write_text(dangling, "made\n")
    check(os.path.islink(dangling) and open(os.path.join(d, "sub", "made.json")).read() == "made\n",
          "write_text to a symlink to a missing target creates the target (and its folder)")

    dev = char_device(d, "common")
    if dev:
        _common.write_text(dev, "x" * 1000)
        check(is_chr(dev), f"write_text to a character device ({dev}) leaves it a character device")
    else:
        print("skip the character-device check: no mknod, and as root the real /dev/null could be replaced")
    check(_common.resolve_output("/dev/null")[0] == "stream", "/dev/null resolves to a stream (written through)")

    code = f"import sys; sys.path.insert(0, {TOOLS!r}); import _common; _common.write_text(sys.argv[1], 'to stdout\\n')"
    for p in ("-", "/dev/stdout"):
        r = run([PY, "-c", code, p], cwd=d)
        check(r.returncode == 0 and r.stdout == b"to stdout\n", f"write_text({p!r}) writes standard output",
              f"rc {r.returncode}, out {r.stdout!r}, err {r.stderr[-300:]!r}")
    check(not os.path.exists(os.path.join(d, "-")), "'-' writes no file named '-'")

    folder = os.path.join(d, "folder")
    os.mkdir(folder)
    try:
        _common.write_text(folder, "x")
        check(False, "write_text to a directory raises OutputError")
    except _common.OutputError as e:
        check("is a directory" in str(e) and os.listdir(folder) == [], "write_text to a directory raises OutputError",
              str(e))

    plain = os.path.join(d, "plain.txt")
    _common.write_text(plain, "one\n")
    _common.write_text(plain, "two\n")
    left = [n for n in os.listdir(d) if n.startswith(".tmp-")]
    check(open(plain).read() == "two\n" and not left, "a regular file is replaced, no temporary left", str(left))

    for what, fn in (("missing", lambda: _common.load_json(os.path.join(d, "nope.json"), "report")),
                     ("not JSON", lambda: _common.load_json(plain, "report")),
                     ("wrong schema", lambda: _common.load_report(write_json(d), "quadsim.x/1"))):
        try:
            fn()
            check(False, f"load_json/load_report: {what} raises InputError")
        except _common.InputError as e:
            check(True, f"load_json/load_report: {what} raises InputError ({e})")


def write_json(d):
    p = os.path.join(d, "doc.json")
    with open(p, "w") as f:
        f.write('{"schema": "quadsim.y/1"}\n')
    return p


def tool_output_checks(d, name, make_args, expect_prefix):
    """`name` writes its output through make_args(out): a FIFO, a symlink, '-', the device, a directory."""
    fifo = os.path.join(d, name + ".fifo")
    os.mkfifo(fifo)
    got = []
    t = read_fifo_in_thread(fifo, got)
    r = run(make_args(fifo), cwd=d, timeout=120)
    if r.returncode != 0:  # unblock the reader
        with open(fifo, "wb"):
            pass
    t.join(10)
    check(r.returncode == 0 and got and got[0].startswith(expect_prefix) and stat.S_ISFIFO(os.lstat(fifo).st_mode),
          f"{name} --output FIFO writes through it and leaves the FIFO",
          f"rc {r.returncode}, read {got[0][:20] if got else None!r}, err {r.stderr[-300:]!r}")

    target = os.path.join(d, name + ".target")
    with open(target, "wb") as f:
        f.write(b"old")
    link = os.path.join(d, name + ".link")
    os.symlink(os.path.basename(target), link)
    r = run(make_args(link), cwd=d, timeout=120)
    check(r.returncode == 0 and os.path.islink(link) and open(target, "rb").read().startswith(expect_prefix),
          f"{name} --output SYMLINK writes the target and keeps the link", f"rc {r.returncode}, err {r.stderr[-300:]!r}")

    r = run(make_args("-"), cwd=d, timeout=120)
    check(r.returncode == 0 and r.stdout.startswith(expect_prefix) and not os.path.exists(os.path.join(d, "-")),
          f"{name} --output - writes standard output (and no file '-')",
          f"rc {r.returncode}, out {r.stdout[:40]!r}, err {r.stderr[-300:]!r}")

    dev = char_device(d, name)
    if dev:
        r = run(make_args(dev), cwd=d, timeout=120)
        check(r.returncode == 0 and is_chr(dev), f"{name} --output {dev} leaves a character device",
              f"rc {r.returncode}, err {r.stderr[-300:]!r}")

    folder = os.path.join(d, name + ".dir")
    os.mkdir(folder)
    r = run(make_args(folder), cwd=d, timeout=120)
    check(r.returncode == 2 and b"--output" in r.stderr and os.listdir(folder) == [],
          f"{name} --output DIRECTORY exits 2 naming --output", f"rc {r.returncode}, err {r.stderr[-300:]!r}")


def missing_module_checks(d, report):
    for module, tool, args in (("numpy", "plot_run.py", [d]), ("matplotlib", "plot_compare.py", [report]),
                               ("numpy", "plot_montecarlo.py", [report])):
        shim = os.path.join(d, "shim_" + module)
        os.makedirs(shim, exist_ok=True)
        with open(os.path.join(shim, module + ".py"), "w") as f:
            f.write(f"raise ImportError('no module named {module} (test shim)')\n")
        r = run([PY, os.path.join(TOOLS, tool)] + args + ["--output", os.path.join(d, "never.png")], cwd=d,
                env={"PYTHONPATH": shim})
        err = r.stderr.decode(errors="replace")
        check(r.returncode == 2 and "install" in err and module in err and "Traceback" not in err
              and not os.path.exists(os.path.join(d, "never.png")),
              f"{tool} without {module}: exit 2 with an install hint, no traceback", f"rc {r.returncode}, err {err[-400:]!r}")


def shared_module_checks():
    for name in sorted(os.listdir(TOOLS)):
        path = os.path.join(TOOLS, name)
        if not (name.endswith(".py") or name in ("stability_gate", "make_goldens")) or name.startswith("_common"):
            continue
        text = open(path, encoding="utf-8").read()
        writes_or_loads = "json.load(" in text or "savefig" in text or "write_text" in text or "write_output" in text
        if name == "_plotlib.py" or writes_or_loads or "open(" in text and '"w"' in text:
            check("import _common" in text, f"{name} uses _common")
        check("json.load(" not in text, f"{name} has no loader of its own (json.load)")
        check("os.replace(" not in text, f"{name} has no atomic write of its own (os.replace)")


def main():
    with tempfile.TemporaryDirectory(prefix="quadsim_outpaths_") as d:
        common_checks(d)
        shared_module_checks()
        fuzz = lambda out: [PY, os.path.join(TOOLS, "fuzz_dict.py"), "--output", out]
        tool_output_checks(d, "fuzz_dict.py", fuzz, b"# Generated by tools/fuzz_dict.py")
        report = os.path.join(d, "mc.json")
        r = run([QUADSIM, "montecarlo", "-n", "6", "-q", "--set", "simulation.duration=1", "-o", report], cwd=d)
        check(r.returncode == 0, "quadsim montecarlo wrote a small report", r.stderr[-300:].decode(errors="replace"))
        have_mpl = run([PY, "-c", "import numpy, matplotlib"]).returncode == 0
        if have_mpl:
            plot = lambda out: [PY, os.path.join(TOOLS, "plot_montecarlo.py"), report, "--dpi", "40", "--output", out]
            tool_output_checks(d, "plot_montecarlo.py", plot, b"\x89PNG\r\n\x1a\n")
        else:
            print("skip plot_montecarlo.py output checks: /usr/bin/python3 has no numpy/matplotlib")
        run_dir = os.path.join(d, "flight")
        r = run([QUADSIM, "run", os.path.join(os.path.dirname(TOOLS), "configs", "tilt30_recovery.json"),
                 "--set", "simulation.duration=0.5", "-o", run_dir], cwd=d)
        cmp_report = os.path.join(d, "cmp.json")
        cfg = os.path.join(os.path.dirname(TOOLS), "configs", "compare")
        r2 = run([QUADSIM, "compare", os.path.join(cfg, "kang_dt.json"), os.path.join(cfg, "px4.json"), "-n", "2", "-q",
                  "--set", "simulation.duration=0.5", "-o", cmp_report], cwd=d)
        check(r.returncode in (0, 3) and r2.returncode == 0, "quadsim run and compare wrote their outputs")
        missing_module_checks(run_dir, cmp_report)
        # The real /dev/null, once the twin survived every tool above.
        if failures == 0 and os.path.exists(os.path.join(d, "null_twin_common")):
            r = run([PY, os.path.join(TOOLS, "fuzz_dict.py"), "--output", "/dev/null"], cwd=d)
            check(r.returncode == 0 and is_chr("/dev/null"), "fuzz_dict.py --output /dev/null leaves /dev/null a device")
    print(f"{failures} failure(s)")
    return min(failures, 100)


if __name__ == "__main__":
    sys.exit(main())
