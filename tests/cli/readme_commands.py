#!/usr/bin/python3
"""Every command shown in README.md and docs/*.md runs (ctest "cli: every command shown in the README and
docs/ runs").

    readme_commands.py QUADSIM SOURCE_DIR [--readme FILE] [--keep] [--list]

0. Pages. README.md, then docs/*.md in name order (a docs/*.intro.md is left out: it is a part that a
   generated page includes, so its commands are read there). --readme FILE reads that one file instead.
   The commands are written as run from the repository's root, on every page, so every page's blocks
   run in the sandbox below alike; "README" below means any of the pages.

1. Extraction. Every fenced code block of a page whose language is empty, sh, bash, shell or
   console is read line by line: `\\` continuations are joined, comments and blank lines dropped, a
   `$ ` prompt stripped. A line is a command of this repository when its first word (after any
   VAR=VALUE assignments) is build/quadsim or quadsim, `bash|sh tools/...`, `tools/...`,
   `python3|/usr/bin/python3 tools/...`, `parallel`, `sbatch`, `ctest`, `cmake`, or a `for` loop that
   calls quadsim. Nothing is listed by name: a command added to the README is picked up by itself.
   Lines of a fenced block that are none of these are printed as ignored. Fewer than
   MIN_QUADSIM_COMMANDS commands calling quadsim (or MIN_COMMANDS in all), over all pages, is a
   failure: the extractor, not the pages, is then broken.

2. Running. Each README code block gets a fresh temporary directory laid out like the repository:
   configs, tools, tests -> the source tree's (symlinks), build -> the directory of QUADSIM, docs a
   copy of the source tree's (the README's plot commands write docs/img/*.png; a symlink would let
   them overwrite the committed pictures), and `quadsim` on PATH. The block's commands run there in
   README order, by `bash -e -o pipefail -c`, so a merge sees the shards, an export the report, a
   replay its report. A command that writes into the source tree's configs/, tools/ or tests/
   through the symlinks, at a path it names, fails (other changes there are only reported: the tree
   is shared and may be edited while the test runs).
   How a command is run is decided by its kind (first word), in run_one():
     - everything else: run as written, except for the run count (REDUCED below);
     - `bash tools/setup.sh MODE`: it installs packages and rebuilds the tree, so it is checked, not
       run: `bash -n` and MODE is one of the script's `case` labels;
     - `sbatch [--array=A-B] SCRIPT ARGS`: SCRIPT must exist and pass `bash -n`; then the array is
       run here, task by task, with Slurm's array variables set (as tests/cli/scale_out.sh does), so
       the block's merge step has its shards;
     - `ctest ...`, `cmake ...`: skipped, with the reason printed: run from inside ctest they would
       run the suite (this test included) again or reconfigure/rebuild the shared build directory.
   SKIP below names any further command, command by command, that cannot be run here, with why.

3. Reduced run counts. `quadsim montecarlo` (or tools/dask_montecarlo.py) with -n/--n N > MAX_RUNS, or
   without -n (the default study is 1000 runs, a config's montecarlo.n can be more), runs with the count
   rewritten to REDUCED_RUNS (or to one more than the largest `--index I` of the block, if larger, so
   that a replay still finds its run); MC_N of an emulated sbatch likewise. Each rewrite is printed.

4. Exit codes. Each command must exit 0 unless EXPECTED_EXIT below names it with the code the README
   documents for it and the README's reason. A command that exits 0 must also have written what its
   `-o`/`--output` names. Every command is printed with its exit code; the script exits 1 listing
   the commands that failed, 2 for bad arguments, 0 when all pass.
"""
import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

# -- explicit tables ----------------------------------------------------------------------------

# Commands that are not run, named one by one (the command exactly as extracted, continuations
# joined, comment dropped) -> the reason. Keep it small: a README command is run unless it is here.
# (bash tools/setup.sh, sbatch, ctest and cmake are handled by kind, see the module docstring.)
SKIP = {
    'BENCH_ARGS="--repeats 7 --mc-flights 600" tools/bench.sh build':
        "docs/performance.md's benchmark: many minutes, and it rewrites docs/performance.md's tables; "
        "the ctest bench_smoke runs its smoke version",
    'build/quadsim montecarlo --importance ce --claim ud_bounded_away_from_zero    '
    '--set \'simulation.integrator={"type":"rk4","substeps":1}\' --is-budget 11000 -o out/is_cv10.json':
        "docs/performance.md's CV-10 % estimate (67 s wall, its budget is its own and not reduced); "
        "docs/falsify.md runs the same estimate at the default budget",
    'PYTHONPATH=build/python tools/dask_montecarlo.py --scheduler tcp://HOST:8786 -n 10000000 --shards 1000 '
    '--shard-dir shards -o all.json':
        "docs/scale_out.md's many-machine Dask recipe needs a scheduler at HOST; its --local form above runs "
        "here, and tests/python/test_cluster.py runs a real LocalCluster",
}

# Commands whose README text documents an exit code other than 0 -> (code, the README's reason).
EXPECTED_EXIT = {
    # 'build/quadsim run configs/open_loop_tumble.json': (3, '"3 | a flight ended with a status ..."'),
    'build/quadsim falsify --claim ud_bounded_away_from_zero -o out/falsify_ud.json':
        (3, '"It stops at the first violation ... and exits 3 when it found one."'),
}

MIN_QUADSIM_COMMANDS = 8   # the README showed 9 commands calling quadsim when this test was written
MIN_COMMANDS = 15          # ... and 17 commands in all (since spread over README.md and docs/*.md)
MAX_RUNS = 200             # a montecarlo above this many runs is reduced ...
REDUCED_RUNS = 20          # ... to this many
TIMEOUT_S = 180            # per command

FENCE = re.compile(r"^\s*(```+|~~~+)\s*([\w+-]*)")
SHELL_LANGS = {"", "sh", "bash", "shell", "console"}
QUADSIM_CALL = re.compile(r"(?:^|(?<=[\s;&|(`]))(?:\./)?(?:build/)?quadsim(?=\s|$|;)")
# (tools/dask_montecarlo.py flies a montecarlo study too, with the same -n.)
MONTECARLO_CALL = re.compile(r"(?:^|(?<=[\s;&|(`]))(?:(?:\./)?(?:build/)?quadsim\s+montecarlo|(?:\./)?tools/dask_montecarlo\.py)"
                             r"(?=\s|$|;)")
# Where a montecarlo invocation's arguments end on its line.
SEGMENT_END = re.compile(r";|&&|\|\||\||:::|\)|`|\n")
RUN_COUNT = re.compile(r"(?<!\S)(-n|--n)(=|\s+)(\S+)")
ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=")


class Command:
    def __init__(self, text, block, line, lang, page="README.md"):
        self.text = text      # as in the README (continuations joined, comment dropped)
        self.block = block    # index of the code block, counted over all pages (a sandbox per block)
        self.line = line      # line number of its first line in its page
        self.lang = lang
        self.page = page      # the page it is shown on, relative to the source tree

    def where(self):
        return f"{self.page}:{self.line}, block {self.block}"

    def words(self):
        try:
            return shlex.split(self.text)
        except ValueError:
            return self.text.split()

    def head(self):
        """First word after VAR=VALUE assignments, and the words from it on."""
        w = self.words()
        i = 0
        while i < len(w) and ASSIGNMENT.match(w[i]):
            i += 1
        return (w[i] if i < len(w) else ""), w[i:]

    def calls_quadsim(self):
        return bool(QUADSIM_CALL.search(self.text))


def strip_comment(line):
    """Drop a shell comment: `#` at the start of a word, outside quotes."""
    quote = None
    prev = " "
    for i, c in enumerate(line):
        if quote:
            if c == quote:
                quote = None
            elif c == "\\" and quote == '"':
                pass
        elif c in "'\"":
            quote = c
        elif c == "#" and prev.isspace():
            return line[:i].rstrip()
        prev = c
    return line.rstrip()


def is_repo_command(cmd):
    first, w = cmd.head()
    if first in ("build/quadsim", "./build/quadsim", "quadsim"):
        return True
    if first in ("bash", "sh", "python3", "/usr/bin/python3"):
        return len(w) > 1 and w[1].startswith("tools/")
    if first.startswith("tools/") or first.startswith("./tools/"):
        return True
    if first == "for":
        return cmd.calls_quadsim()
    return first in ("parallel", "sbatch", "ctest", "cmake")


def extract(readme_text, page="README.md", first_block=0):
    """(commands, ignored lines) of a page's fenced shell blocks, in page order; blocks are numbered
    from first_block."""
    commands, ignored = [], []
    block = first_block - 1
    fence = None          # the open fence's marker, or None outside a block
    lang = ""
    pending, pending_line = "", 0
    for n, raw in enumerate(readme_text.splitlines(), 1):
        m = FENCE.match(raw)
        if fence is None:
            if m:
                fence, lang = m.group(1), m.group(2).lower()
                block += 1
            continue
        if m and m.group(1).startswith(fence) and not m.group(2):
            fence, pending = None, ""
            continue
        if lang not in SHELL_LANGS:
            continue
        line = raw.rstrip()
        if not pending:
            pending_line = n
            if lang == "console" or line.lstrip().startswith("$ "):
                if not line.lstrip().startswith("$ "):
                    continue   # console output, not a command
                line = line.lstrip()[2:]
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        text = strip_comment(pending + line).strip()
        pending = ""
        if not text or text.startswith("#"):
            continue
        text = re.sub(r"\s+", " ", text) if "'" not in text and '"' not in text else text
        cmd = Command(text, block, pending_line, lang, page)
        (commands if is_repo_command(cmd) else ignored).append(cmd)
    return commands, ignored, block + 1


def page_files(src, readme=None):
    """The pages to read: README.md then docs/*.md (no *.intro.md), or just `readme`."""
    if readme:
        return [readme]
    pages = [os.path.join(src, "README.md")]
    docs = os.path.join(src, "docs")
    if os.path.isdir(docs):
        pages += sorted(os.path.join(docs, f) for f in os.listdir(docs)
                        if f.endswith(".md") and not f.endswith(".intro.md"))
    return pages


def extract_pages(src, files):
    commands, ignored, nblocks = [], [], 0
    for path in files:
        with open(path, encoding="utf-8") as f:
            text = f.read()
        rel = os.path.relpath(path, src) if os.path.realpath(path).startswith(src + os.sep) else path
        c, i, nblocks = extract(text, rel, nblocks)
        commands += c
        ignored += i
    return commands, ignored


# -- rewriting the run count --------------------------------------------------------------------

def block_min_runs(commands, block):
    """One more than the largest `--index I` of the block: a reduced study must still hold run I."""
    top = -1
    for c in commands:
        if c.block == block:
            for m in re.finditer(r"--index(?:=|\s+)(\d+)", c.text):
                top = max(top, int(m.group(1)))
    return max(REDUCED_RUNS, top + 1)


def reduce_runs(text, reduced):
    """The command with every large `quadsim montecarlo` run count set to `reduced`, and notes."""
    notes = []
    out, pos = [], 0
    for m in MONTECARLO_CALL.finditer(text):
        if m.start() < pos:
            continue
        end_m = SEGMENT_END.search(text, m.end())
        end = end_m.start() if end_m else len(text)
        seg = text[m.end():end]
        if re.search(r"(?<!\S)(--help|-h)(?!\S)", seg):
            continue
        # --importance ce flies its own budget (--is-level-size, --is-budget) and refuses -n: left as it is.
        if re.search(r"(?<!\S)--importance(=|\s+)(?!none\b)\S", seg):
            notes.append("montecarlo --importance: its budget is its own (not reduced)")
            continue
        counts = list(RUN_COUNT.finditer(seg))
        if counts:
            new_seg, last = [], 0
            for c in counts:
                value = c.group(3)
                if value.isdigit() and int(value) > MAX_RUNS:
                    new_seg.append(seg[last:c.start(3)] + str(reduced))
                    last = c.end(3)
                    notes.append(f"{c.group(1)} {value} reduced to {c.group(1)} {reduced}")
            new_seg.append(seg[last:])
            seg = "".join(new_seg)
        else:
            seg = f" -n {reduced}" + seg
            notes.append(f"montecarlo without -n (a study of montecarlo.n runs, 1000 for the default) "
                         f"given -n {reduced}")
        out.append(text[pos:m.end()] + seg)
        pos = end
    out.append(text[pos:])
    return "".join(out), notes


# -- the sandbox --------------------------------------------------------------------------------

def make_workdir(root, block, src, bindir, pathdir):
    d = os.path.join(root, f"block{block}")
    os.makedirs(d)
    for name in ("configs", "tools", "tests"):
        os.symlink(os.path.join(src, name), os.path.join(d, name))
    os.symlink(bindir, os.path.join(d, "build"))
    if os.path.isdir(os.path.join(src, "docs")):
        shutil.copytree(os.path.join(src, "docs"), os.path.join(d, "docs"), symlinks=True)
    return d


def snapshot(src):
    """(path -> (size, mtime)) of the source tree parts the sandbox links to."""
    state = {}
    for name in ("configs", "tools", "tests", "docs"):
        for dirpath, dirnames, filenames in os.walk(os.path.join(src, name)):
            dirnames[:] = [x for x in dirnames if x != "__pycache__"]
            for f in filenames:
                p = os.path.join(dirpath, f)
                try:
                    st = os.lstat(p)
                except OSError:
                    continue
                state[p] = (st.st_size, st.st_mtime_ns)
    return state


def changed(before, after):
    return sorted(p for p in set(before) | set(after) if before.get(p) != after.get(p))


def output_names(text):
    """The literal files/directories a command names with -o/--output (templates left out)."""
    names = []
    for m in re.finditer(r"(?<!\S)(-o|--output)(?:=|\s+)(\S+)", text):
        v = m.group(2)
        if not re.search(r"[{}$*?`()]", v):
            names.append(v)
    return names


def run_shell(text, cwd, env, extra_env=None):
    e = dict(env)
    if extra_env:
        e.update(extra_env)
    t0 = time.monotonic()
    try:
        p = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", text], cwd=cwd, env=e,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=TIMEOUT_S)
        rc, log = p.returncode, p.stdout.decode(errors="replace")
    except subprocess.TimeoutExpired as ex:
        rc, log = None, (ex.stdout or b"").decode(errors="replace") + f"\n[timed out after {TIMEOUT_S} s]"
    return rc, log, time.monotonic() - t0


def check_setup(words, src):
    """`bash tools/setup.sh MODE`: bash -n, and MODE is a case label of the script."""
    script = os.path.join(src, words[1])
    if not os.path.isfile(script):
        return 1, f"no {words[1]} in the source tree"
    p = subprocess.run(["bash", "-n", script], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    if p.returncode != 0:
        return 1, f"bash -n {words[1]}: " + p.stdout.decode(errors="replace")
    modes = words[2:]
    with open(script) as f:
        body = f.read()
    for mode in modes:
        if mode.startswith("-"):
            continue
        if not re.search(r"^\s*(?:[\w-]+\|)*" + re.escape(mode) + r"(?:\|[\w-]+)*\)", body, re.M):
            return 1, f"{words[1]} has no mode `{mode}` (not one of its case labels)"
    return 0, f"checked, not run (it installs packages with apt-get and rebuilds the tree): " \
              f"bash -n {words[1]} passes" + (f", mode {' '.join(modes)} exists" if modes else "")


def parse_array(spec):
    """Task ids of an sbatch --array spec (`1-64`, `1-64%8`, `1,3,5-7`, `1-7:2`)."""
    spec = spec.split("%")[0]
    ids = []
    for part in spec.split(","):
        step = 1
        if ":" in part:
            part, s = part.split(":")
            step = int(s)
        if "-" in part:
            a, b = part.split("-")
            ids.extend(range(int(a), int(b) + 1, step))
        else:
            ids.append(int(part))
    return ids


def run_sbatch(cmd, words, cwd, env, src, reduced):
    """`sbatch [opts] SCRIPT ARGS`: SCRIPT exists and passes bash -n; its array runs here."""
    i, array, wrap = 1, None, None
    while i < len(words) and words[i].startswith("-"):
        w = words[i]
        if w.startswith("--array="):
            array = w.split("=", 1)[1]
        elif w in ("--array", "-a") and i + 1 < len(words):
            array = words[i + 1]
            i += 1
        elif w.startswith("-a") and len(w) > 2:
            array = w[2:]
        elif w.startswith("--wrap="):
            wrap = w.split("=", 1)[1]
        elif w == "--wrap" and i + 1 < len(words):
            wrap = words[i + 1]
            i += 1
        i += 1
    notes = []
    if wrap is not None:
        text, notes = reduce_runs(wrap, reduced)
        rc, log, _ = run_shell(text, cwd, env)
        return rc, log, notes + ["sbatch --wrap: the wrapped command run here"]
    if i >= len(words):
        return 1, "sbatch names no script", notes
    script, args = words[i], words[i + 1:]
    path = os.path.join(src, script) if not os.path.isabs(script) else script
    if not os.path.isfile(path):
        return 1, f"sbatch script {script} does not exist", notes
    p = subprocess.run(["bash", "-n", path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    if p.returncode != 0:
        return 1, f"bash -n {script}: " + p.stdout.decode(errors="replace"), notes
    notes.append(f"{script} exists and passes bash -n")
    try:
        ids = parse_array(array) if array else []
    except ValueError:
        return 1, f"cannot read --array={array}", notes
    extra = dict(w.split("=", 1) for w in cmd.words()[:cmd.words().index(words[0])]
                 if ASSIGNMENT.match(w))          # VAR=VALUE before sbatch
    mc_n = extra.get("MC_N", env.get("MC_N"))
    if mc_n is None or (mc_n.isdigit() and int(mc_n) > MAX_RUNS):
        extra["MC_N"] = str(reduced)
        notes.append(f"MC_N {mc_n or '(default 1000000)'} reduced to {reduced}")
    logs = []
    tasks = ids or [None]
    notes.append(f"{'array tasks ' + str(ids[0]) + '..' + str(ids[-1]) if ids else 'the job'} run here, "
                 f"one after another, with Slurm's array variables set")
    for k in tasks:
        e = dict(extra)
        if k is not None:
            e.update(SLURM_ARRAY_TASK_ID=str(k), SLURM_ARRAY_TASK_COUNT=str(len(ids)),
                     SLURM_ARRAY_TASK_MIN=str(min(ids)), SLURM_ARRAY_TASK_MAX=str(max(ids)),
                     SLURM_ARRAY_JOB_ID="1", SLURM_JOB_ID=str(k))
        rc, log, _ = run_shell(" ".join(shlex.quote(x) for x in ["bash", script] + args), cwd, env, e)
        if rc != 0:
            return rc, f"array task {k}: exit {rc}\n{log}", notes
        logs.append(log)
    return 0, "".join(logs), notes


# -- main ---------------------------------------------------------------------------------------

def tail(text, n=25):
    lines = text.rstrip().splitlines()
    return "\n".join("      | " + l for l in lines[-n:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("quadsim", help="the quadsim binary (its directory becomes build/)")
    ap.add_argument("source_dir", help="the repository (configs/, tools/, tests/, docs/, README.md)")
    ap.add_argument("--readme", help="read only this page (default SOURCE_DIR/README.md and SOURCE_DIR/docs/*.md)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directories")
    ap.add_argument("--list", action="store_true", help="only list the commands found")
    a = ap.parse_args()

    src = os.path.realpath(a.source_dir)
    binary = os.path.realpath(a.quadsim)
    if not os.access(binary, os.X_OK):
        print(f"FAIL: no quadsim binary at {a.quadsim}", file=sys.stderr)
        return 2
    files = page_files(src, a.readme)
    commands, ignored = extract_pages(src, files)

    n_quadsim = sum(c.calls_quadsim() for c in commands)
    print(f"{len(commands)} commands in the fenced code blocks of {len(files)} pages "
          f"({n_quadsim} call quadsim):")
    for c in commands:
        print(f"  [{c.where()}] {c.text}")
    for c in ignored:
        print(f"  ignored, not a command of this repository [{c.page}:{c.line}]: {c.text}")
    if n_quadsim < MIN_QUADSIM_COMMANDS or len(commands) < MIN_COMMANDS:
        print(f"FAIL: found {n_quadsim} commands calling quadsim (need >= {MIN_QUADSIM_COMMANDS}) and "
              f"{len(commands)} in all (need >= {MIN_COMMANDS}): the extractor is broken")
        return 1
    unknown = [k for k in list(SKIP) + list(EXPECTED_EXIT) if k not in {c.text for c in commands}]
    if unknown:
        print("FAIL: the SKIP / EXPECTED_EXIT tables name commands no page shows any more:")
        for k in unknown:
            print(f"  {k}")
        return 1
    if a.list:
        return 0

    root = tempfile.mkdtemp(prefix="quadsim_readme_")
    pathdir = os.path.join(root, "_bin")
    os.makedirs(pathdir)
    os.symlink(binary, os.path.join(pathdir, "quadsim"))
    env = dict(os.environ)
    env["PATH"] = pathdir + os.pathsep + env.get("PATH", "/usr/bin:/bin")
    env["MPLBACKEND"] = "Agg"
    env["MPLCONFIGDIR"] = os.path.join(root, "_mpl")
    env["PYTHONDONTWRITEBYTECODE"] = "1"   # no tools/__pycache__ written through the symlink
    for k in [k for k in env if k.startswith("SLURM_")]:
        del env[k]

    t_start = time.monotonic()
    failures, skipped, reduced_list = [], [], []
    workdirs = {}
    before = snapshot(src)
    try:
        print("\nrunning (one temporary directory per code block, commands in page order):")
        for c in commands:
            if c.block not in workdirs:
                workdirs[c.block] = make_workdir(root, c.block, src, os.path.dirname(binary), pathdir)
            cwd = workdirs[c.block]
            first, words = c.head()
            expected, why = EXPECTED_EXIT.get(c.text, (0, None))
            reduced = block_min_runs(commands, c.block)
            notes, log, rc, dt = [], "", None, 0.0
            t0 = time.monotonic()

            if c.text in SKIP:
                kind = "skip"
                notes.append(SKIP[c.text])
            elif first in ("ctest", "cmake"):
                kind = "skip"
                notes.append(f"`{first}` is not run from inside the test suite: ctest would run the "
                             f"suite (this test included) again, cmake would reconfigure or rebuild "
                             f"the shared build directory")
            elif first in ("bash", "sh") and len(words) > 1 and \
                    os.path.basename(words[1]) == "setup.sh":
                kind = "check"
                rc, msg = check_setup(words, src)
                notes.append(msg)
            elif first == "sbatch":
                kind = "check"
                rc, log, more = run_sbatch(c, words, cwd, env, src, reduced)
                notes.extend(more)
                if any("reduced to" in m for m in more):
                    reduced_list.append((c, c.text, [m for m in more if "reduced to" in m]))
            else:
                kind = "run"
                text, more = reduce_runs(c.text, reduced)
                notes.extend(more)
                if more:
                    reduced_list.append((c, text, more))
                    notes.append(f"ran: {text}")
                rc, log, _ = run_shell(text, cwd, env)
            dt = time.monotonic() - t0

            problems = []
            if kind == "skip":
                skipped.append((c, notes[-1]))
                status = "SKIP"
            else:
                if rc != expected:
                    problems.append(f"exit {rc}, README implies {expected}" +
                                    (f" ({why})" if why else ""))
                if kind == "run" and rc == 0:
                    for name in output_names(c.text):
                        if not os.path.lexists(os.path.join(cwd, name)):
                            problems.append(f"exit 0 but its output {name} does not exist")
                # The shared source tree may be edited by others while this runs: a change is
                # the command's doing (a failure) only under a path the command itself names.
                after = snapshot(src)
                touched = changed(before, after)
                before = after
                named = {os.path.join(src, os.path.normpath(w)) for w in c.words()
                         if w.split("/")[0] in ("configs", "tools", "tests", "docs")}
                mine = [p for p in touched if p in named or any(p.startswith(d + os.sep) for d in named)]
                if mine:
                    problems.append("wrote into the source tree (through the sandbox's symlinks): " +
                                    ", ".join(mine[:10]))
                elif touched:
                    notes.append(f"note: {len(touched)} source file(s) changed meanwhile, none that "
                                 f"this command names (someone else editing?): " + ", ".join(touched[:3]))
                status = "FAIL" if problems else "ok"
            code = "-" if rc is None and kind == "skip" else rc
            print(f"{status:4} exit {code} (expected {expected})  {dt:5.1f} s  "
                  f"[{c.where()}] {c.text}")
            for note in notes:
                print(f"       {note}")
            if problems:
                for p in problems:
                    print(f"       FAIL: {p}")
                if log.strip():
                    print(tail(log))
                if any(f.block == c.block for f, _ in failures):
                    problems.append("an earlier command of its block failed: this may follow from it")
                    print(f"       ({problems[-1]})")
                failures.append((c, problems))
    finally:
        if a.keep:
            print(f"\ntemporary directories kept in {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)

    total = time.monotonic() - t_start
    print(f"\n{len(commands)} commands: {len(commands) - len(failures) - len(skipped)} passed, "
          f"{len(skipped)} skipped, {len(failures)} failed; {len(reduced_list)} run with a reduced "
          f"run count; {total:.1f} s")
    if skipped:
        print("skipped:")
        for c, reason in skipped:
            print(f"  {c.text}\n      {reason}")
    if reduced_list:
        print("reduced:")
        for c, text, notes in reduced_list:
            print(f"  {c.text}\n      {'; '.join(notes)}")
    if failures:
        print("FAILED commands:")
        for c, problems in failures:
            print(f"  [{c.where()}] {c.text}\n      " + "; ".join(problems))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
