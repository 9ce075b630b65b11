#!/usr/bin/env python3
"""tools/setup.sh checked without installing or building anything.

    test_setup_script.py [SOURCE_DIR]

- bash -n on the set-up scripts and .ci/run;
- usage errors (unknown mode, extra arguments, bad --print-packages) exit 2 before anything runs;
- --print-packages MODE lists exactly the packages of the script's header and of this test's own table,
  and every find_package() of the CMake files and every non-standard Python import of tools/ and tests/
  has its Debian package in the modes that need it; libsundials-dev is in none;
- each mode, run in a copy of the scripts with apt-get, dpkg-query, cmake, ctest, sudo and the binary
  replaced by stubs that record their arguments: what it installs (--no-install-recommends), configures
  and builds (run: only the quadsim target, no tests), that libsundials-dev is installed only on the
  fallback path, and that each step's time is printed on stderr.
Exit 0 when every check passes, 1 with a FAIL line per failed check.
"""
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile

SRC = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", ".."))

# What each mode must install: this test's own statement of the contract (tools/setup.sh's header too).
RUN = {"g++", "gcc", "make", "cmake", "xz-utils", "libeigen3-dev", "libcli11-dev", "nlohmann-json3-dev",
       "libboost-math-dev", "libnlopt-cxx-dev"}
BUILD = RUN | {"catch2"}
TEST = BUILD | {"parallel", "python3", "python3-numpy", "python3-matplotlib", "git", "python3-dev", "pybind11-dev",
                "python3-pytest", "python3-distributed"}
EXPECTED = {"run": RUN, "build": BUILD, "test": TEST}

# CMake package -> the Debian package and the first mode that needs it (None: nothing to install).
CMAKE_PACKAGES = {
    "Eigen3": ("libeigen3-dev", "run"), "nlohmann_json": ("nlohmann-json3-dev", "run"),
    "CLI11": ("libcli11-dev", "run"), "Boost": ("libboost-math-dev", "run"),
    "NLopt": ("libnlopt-cxx-dev", "run"), "Threads": (None, None),
    "SUNDIALS": ("cmake", "run"),  # built from source by tools/build_sundials.sh (gcc make cmake xz-utils)
    "Catch2": ("catch2", "build"),
    "pybind11": ("pybind11-dev", "test"),  # the Python module, built when found (docs/python.md)
}
# Python module -> Debian package (needed by the tests, so in `test`).
PYTHON_PACKAGES = {"numpy": "python3-numpy", "matplotlib": "python3-matplotlib", "pytest": "python3-pytest",
                   "distributed": "python3-distributed"}

failures = []


def check(ok, what, detail=""):
    """Prints ok/FAIL and the check; on failure also DETAIL (what was seen)."""
    print(("ok   " if ok else "FAIL ") + what + ("" if ok or not detail else f"\n     {detail}"))
    if not ok:
        failures.append(what)
    return ok


def run(args, env=None, cwd=None):
    """Runs ARGS in its own process group, killed whole after 60 s (a set-up that builds must not linger)."""
    p = subprocess.Popen(args, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        err += "\n(killed after 60 s)"
    return subprocess.CompletedProcess(args, p.returncode, out, err)


def setup_in(repo, *args, env=None):
    return run(["bash", os.path.join(repo, "tools", "setup.sh"), *args], env=env, cwd=repo)


def syntax():
    for rel in ("tools/setup.sh", "tools/build_sundials.sh", "tools/fuzz.sh", "tools/sanitize.sh", ".ci/run"):
        p = run(["bash", "-n", os.path.join(SRC, rel)])
        check(p.returncode == 0, f"bash -n {rel} {p.stderr.strip()}")


def header_lists():
    """The `#   MODE: [+] pkg...` lines of setup.sh's header, cumulative."""
    out, acc = {}, set()
    for line in open(os.path.join(SRC, "tools", "setup.sh")):
        m = re.match(r"#\s+(run|build|test):\s+(\+\s+)?(.*)$", line)
        if m:
            acc = (acc if m.group(2) else set()) | set(m.group(3).split())
            out[m.group(1)] = set(acc)
    return out


def package_lists():
    documented = header_lists()
    printed = {}
    for mode, want in EXPECTED.items():
        with Sandbox() as sb:  # stubs first on PATH: a set-up that ignored the option would install nothing
            p = sb.setup("--print-packages", mode)
            check(not sb.calls(), f"--print-packages {mode} calls no apt-get, dpkg-query or cmake")
        got = p.stdout.split()
        printed[mode] = set(got)
        check(p.returncode == 0 and set(got) == want,
              f"--print-packages {mode} is the expected list (missing {sorted(want - set(got))}, "
              f"extra {sorted(set(got) - want)}, exit {p.returncode})")
        check(len(got) == len(set(got)), f"--print-packages {mode} names each package once")
        check(documented.get(mode) == want, f"the header documents {mode}'s list "
              f"({sorted(documented.get(mode, set()) ^ want)} differ)")
        check("libsundials-dev" not in got, f"{mode} does not install libsundials-dev (the fallback does)")
    check(printed["run"] <= printed["build"] <= printed["test"], "run's packages <= build's <= test's")
    return printed


def cmake_coverage(printed):
    order = ["run", "build", "test"]
    for rel in ("CMakeLists.txt", "tests/CMakeLists.txt", "bench/CMakeLists.txt"):
        path = os.path.join(SRC, rel)
        if not os.path.exists(path):
            continue
        for name in re.findall(r"find_package\(\s*(\w+)", open(path).read()):
            if not check(name in CMAKE_PACKAGES, f"{rel}: find_package({name}) has a Debian package in "
                         "tools/setup.sh and in this test's table"):
                continue
            deb, first = CMAKE_PACKAGES[name]
            for mode in order[order.index(first):] if first else []:
                check(deb in printed[mode], f"{rel}: find_package({name}) -> {deb} is installed by {mode}")
        if rel == "tests/CMakeLists.txt":
            check("catch2" not in printed["run"], "run does not install catch2 (it builds no test)")


def imported_modules(path):
    """The top-level modules a Python file imports: import statements (parsed, so a docstring's words are
    not taken for one) and the names passed to tools/_common.py's require_modules(prog, "numpy", ...)."""
    import ast
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module.split(".")[0])
        elif isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if name == "require_modules":
                found.update(a.value.split(".")[0] for a in node.args[1:]
                             if isinstance(a, ast.Constant) and isinstance(a.value, str))
    return found


def python_coverage(printed):
    local = {os.path.splitext(f)[0] for f in os.listdir(os.path.join(SRC, "tools"))}
    local.add("quadsim")  # this project's own Python module (src/python), built by cmake
    files = []
    for top in ("tools", "tests"):
        for d, _, names in os.walk(os.path.join(SRC, top)):
            for n in names:
                p = os.path.join(d, n)
                first = open(p, "rb").readline()
                if n.endswith(".py") or (b"python" in first and first.startswith(b"#!")):
                    files.append(p)
    seen, done = set(), set()
    for p in files:
        for top in sorted(imported_modules(p)):
            if top in sys.stdlib_module_names or top in local or top == "__future__":
                continue
            seen.add(top)
            if (p, top) in done:
                continue
            done.add((p, top))
            if check(top in PYTHON_PACKAGES, f"{os.path.relpath(p, SRC)}: import {top} has a Debian package"):
                check(PYTHON_PACKAGES[top] in printed["test"], f"import {top}: test installs {PYTHON_PACKAGES[top]}")
    check({"numpy", "matplotlib"} <= seen, "the import scan finds the plot tools' numpy and matplotlib")


def usage_errors():
    for args in (["bogus"], ["run", "extra"], ["--print-packages"], ["--print-packages", "bogus"],
                 ["--print-packages", "run", "extra"], ["Run"]):
        with Sandbox() as sb:
            p = sb.setup(*args)
            check(p.returncode == 2 and "usage:" in p.stderr and not sb.calls() and not sb.exists("build"),
                  f"setup.sh {' '.join(args)}: exit 2 with usage, nothing called or created "
                  f"(exit {p.returncode}, calls {[c[0] for c in sb.calls()]})")


STUB = """#!/bin/bash
{ printf '%s' "$(basename "$0")"; printf '\\t%s' "$@"; printf '\\n'; } >> "$STUB_LOG"
case "$(basename "$0")" in
  dpkg-query)  # installed: the names in STUB_INSTALLED, or everything for ALL
    pkg="${!#}"
    case " $STUB_INSTALLED " in *" ALL "* | *" $pkg "*) printf 'install ok installed' ;; *) exit 1 ;; esac ;;
  sudo) exec "$@" ;;
  tee) cat >/dev/null ;;
esac
exit 0
"""


class Sandbox:
    """A copy of tools/setup.sh and tools/build_sundials.sh with stubs first on PATH."""

    def __enter__(self):
        self.dir = tempfile.mkdtemp(prefix="quadsim_setup_test_")
        self.repo = os.path.join(self.dir, "repo")
        os.makedirs(os.path.join(self.repo, "tools"))
        for f in ("setup.sh", "build_sundials.sh"):
            shutil.copy(os.path.join(SRC, "tools", f), os.path.join(self.repo, "tools", f))
        stubs = os.path.join(self.dir, "stubs")
        os.makedirs(stubs)
        for name in ("apt-get", "dpkg-query", "cmake", "ctest", "sudo", "tee"):
            path = os.path.join(stubs, name)
            with open(path, "w") as f:
                f.write(STUB)
            os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)
        self.log = os.path.join(self.dir, "calls.log")
        open(self.log, "w").close()
        self.env = dict(os.environ, PATH=stubs + os.pathsep + os.environ.get("PATH", ""), STUB_LOG=self.log,
                        STUB_INSTALLED="", SUNDIALS_CFLAGS="-O1", JOBS="2")
        for k in ("BUILD_DIR", "QUADSIM_SKIP_APT", "QUADSIM_SUNDIALS_SOURCE"):
            self.env.pop(k, None)
        return self

    def __exit__(self, *exc):
        shutil.rmtree(self.dir, ignore_errors=True)

    def setup(self, *args, **env):
        return setup_in(self.repo, *args, env=dict(self.env, **env))

    def exists(self, rel):
        return os.path.exists(os.path.join(self.repo, rel))

    def calls(self, name=None):
        rows = [line.rstrip("\n").split("\t") for line in open(self.log) if line.strip()]
        return [r for r in rows if name is None or r[0] == name]

    def write(self, rel, text, executable=False):
        path = os.path.join(self.repo, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)
        if executable:
            os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)

    def built_sundials(self):
        """A finished source install as tools/build_sundials.sh leaves it (its stamp for -O1)."""
        prefix = os.path.join(self.repo, "build", "_deps", "sundials-install")
        self.write("build/_deps/sundials-install/lib/cmake/sundials/SUNDIALSConfig.cmake", "# stub\n")
        self.write("build/_deps/sundials-install/.quadsim-sundials-stamp", "sundials 6.4.1 cflags=-O1\n")
        return os.path.join(prefix, "lib", "cmake", "sundials")

    def fake_binary(self):
        self.write("build/quadsim", '#!/bin/bash\n{ printf quadsim; printf "\\t%s" "$@"; printf "\\n"; } >> "$STUB_LOG"\n',
                   executable=True)


def installs(sb):
    """The package sets of each apt-get install call, and whether each had --no-install-recommends."""
    out = []
    for c in sb.calls("apt-get"):
        if "install" in c:
            out.append(({a for a in c[1:] if not a.startswith("-") and a != "install"},
                        "--no-install-recommends" in c))
    return out


def configure_args(sb):
    return [c for c in sb.calls("cmake") if "-S" in c]


def build_args(sb):
    return [c for c in sb.calls("cmake") if "--build" in c]


def timing_lines(stderr):
    return re.findall(r"^setup: (.+) took \d+\.\d s$", stderr, re.M)


def check_timing(stderr, mode, last):
    steps = timing_lines(stderr)
    want = ["apt", "SUNDIALS", "cmake configure", "build"] + ([last] if last else []) + [f"all steps of {mode}"]
    ok = len(steps) == len(want) and all(s.startswith(w) for s, w in zip(steps, want))
    check(ok, f"{mode}: one timing line per step on stderr, in order {want} (got {steps})")


def mode_run():
    with Sandbox() as sb:
        sdir = sb.built_sundials()
        sb.fake_binary()
        p = sb.setup("run")
        check(p.returncode == 0, "run (stubbed): exit 0", f"exit {p.returncode}: {p.stderr[-400:]}")
        ins = installs(sb)
        check(len(ins) == 1 and ins[0][0] == RUN and ins[0][1],
              f"run installs exactly its packages, --no-install-recommends (got {ins})")
        cfg = configure_args(sb)
        check(len(cfg) == 1 and f"-DSUNDIALS_DIR={sdir}" in cfg[0],
              f"run configures with the source-built SUNDIALS (got {cfg})")
        check(len(cfg) == 1 and "-DQUADSIM_BUILD_TESTS=OFF" in cfg[0] and "-DQUADSIM_BUILD_BENCH=OFF" in cfg[0],
              "run configures a new build tree without tests and benchmarks (Catch2 is not installed)")
        b = build_args(sb)
        check(len(b) == 1 and b[0][-2:] == ["--target", "quadsim"], f"run builds only the quadsim target (got {b})")
        q = sb.calls("quadsim")
        check(len(q) == 1 and q[0][1] == "montecarlo" and not sb.calls("ctest"),
              f"run runs quadsim montecarlo and no ctest (got {q})")
        check_timing(p.stderr, "run", "run (quadsim montecarlo)")

    with Sandbox() as sb:  # a tree configured by build/test keeps its tests; nothing missing: no apt
        sb.built_sundials()
        sb.fake_binary()
        sb.write("build/CMakeCache.txt", "QUADSIM_BUILD_TESTS:BOOL=ON\nQUADSIM_BUILD_BENCH:BOOL=ON\n")
        p = sb.setup("run", STUB_INSTALLED="ALL")
        cfg = configure_args(sb)
        check(p.returncode == 0 and not sb.calls("apt-get"), "run with everything installed calls no apt-get")
        check(len(cfg) == 1 and not any(a.startswith("-DQUADSIM_BUILD_") for a in cfg[0]),
              f"run keeps the tests of a tree configured with them (got {cfg})")


def mode_test_and_build():
    for mode, want in (("test", TEST), ("build", BUILD)):
        with Sandbox() as sb:
            sb.built_sundials()
            p = sb.setup(mode)
            ins = installs(sb)
            check(p.returncode == 0 and len(ins) == 1 and ins[0][0] == want and ins[0][1],
                  f"{mode} installs exactly its packages, --no-install-recommends (got {ins})")
            cfg = configure_args(sb)
            check(len(cfg) == 1 and "-DQUADSIM_BUILD_TESTS=ON" in cfg[0] and "-DQUADSIM_BUILD_BENCH=ON" in cfg[0],
                  f"{mode} configures tests and benchmarks (got {cfg})")
            b = build_args(sb)
            check(len(b) == 1 and "--target" not in b[0], f"{mode} builds every target (got {b})")
            check(len(sb.calls("ctest")) == (1 if mode == "test" else 0), f"{mode}: ctest called only by test")
            check_timing(p.stderr, mode, "test (ctest)" if mode == "test" else None)


def fallback():
    # The source build fails (a corrupt source tarball: tar fails): libsundials-dev is installed then.
    with Sandbox() as sb:
        sb.fake_binary()
        sb.write("build/_deps/sundials-src/sundials_6.4.1+dfsg1.orig.tar.xz", "not a tarball\n")
        p = sb.setup("run")
        ins = installs(sb)
        check(p.returncode == 0 and len(ins) == 2 and ins[0][0] == RUN and ins[1] == ({"libsundials-dev"}, True),
              "a failed source build installs libsundials-dev, --no-install-recommends, after run's packages",
              f"installs {ins}; stderr {p.stderr[-300:]}")
        cfg = configure_args(sb)
        check(len(cfg) == 1 and "-USUNDIALS_DIR" in cfg[0] and not any(a.startswith("-DSUNDIALS_DIR") for a in cfg[0]),
              f"the fallback configures with the system SUNDIALS (got {cfg})")
        check("using Debian's libsundials-dev" in p.stderr, "the fallback says so on stderr")
    # Switched off: the same, in build mode.
    with Sandbox() as sb:
        p = sb.setup("build", QUADSIM_SUNDIALS_SOURCE="0")
        ins = installs(sb)
        check(p.returncode == 0 and len(ins) == 2 and ins[0][0] == BUILD and ins[1] == ({"libsundials-dev"}, True),
              f"QUADSIM_SUNDIALS_SOURCE=0 installs libsundials-dev after build's packages (got {ins})")
    # QUADSIM_SKIP_APT=1: nothing installed, on either path.
    with Sandbox() as sb:
        p = sb.setup("build", QUADSIM_SKIP_APT="1")
        check(p.returncode == 0 and not sb.calls("apt-get") and not sb.calls("dpkg-query"),
              f"QUADSIM_SKIP_APT=1: no apt-get or dpkg-query call, the source build's failure included "
              f"(got {sb.calls('apt-get')})")
        check(len(configure_args(sb)) == 1 and "-USUNDIALS_DIR" in configure_args(sb)[0],
              "QUADSIM_SKIP_APT=1 without a source: configured with the system SUNDIALS")


def main():
    syntax()
    printed = package_lists()
    cmake_coverage(printed)
    python_coverage(printed)
    usage_errors()
    mode_run()
    mode_test_and_build()
    fallback()
    print(f"{len(failures)} failed" if failures else "all setup.sh checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
