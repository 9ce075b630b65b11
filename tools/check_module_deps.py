#!/usr/bin/python3
"""Module dependencies of quadsim from its #include lines, against the intended one-way order
(../shared/LAYOUT.md, with util, the JSON and error helpers every module shares, below math): util <- math <- model <- control <- sim <- verify <- montecarlo <- io <- cli <- python (the Python module, src/python, uses no cli).

    tools/check_module_deps.py            print every edge "A -> B (n includes)" and every cycle
    tools/check_module_deps.py --strict   exit 1 if there is a cycle or an edge against the order

A module is the folder under include/quadsim/ and src/ (src/cli is "cli"). An edge A -> B means a file of A
includes "quadsim/B/...".
"""
import argparse
import pathlib
import re
import sys

ORDER = ["util", "math", "model", "control", "sim", "verify", "montecarlo", "io", "cli", "python"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"quadsim/([a-z_]+)/([^"]+)"', re.M)


def edges(root):
    out = {}
    for base in (root / "include" / "quadsim", root / "src"):
        for f in base.rglob("*"):
            if f.suffix not in (".hpp", ".cpp", ".h"):
                continue
            mod = f.relative_to(base).parts[0]
            for m in INCLUDE.finditer(f.read_text(errors="replace")):
                dep = m.group(1)
                if dep != mod:
                    out.setdefault((mod, dep), []).append(f"{f.relative_to(root)} -> quadsim/{dep}/{m.group(2)}")
    return out


def cycles(graph):
    found, seen = [], set()

    def dfs(node, path):
        for nxt in sorted(graph.get(node, ())):
            if nxt in path:
                cyc = path[path.index(nxt):] + [nxt]
                key = frozenset(cyc)
                if key not in seen:
                    seen.add(key)
                    found.append(cyc)
            elif len(path) < len(graph) + 1:
                dfs(nxt, path + [nxt])

    for n in sorted(graph):
        dfs(n, [n])
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=str(pathlib.Path(__file__).resolve().parent.parent))
    ap.add_argument("--strict", action="store_true", help="exit 1 on a cycle or an edge against the order")
    ap.add_argument("-v", "--verbose", action="store_true", help="list the includes behind each edge")
    a = ap.parse_args()
    e = edges(pathlib.Path(a.root))
    graph = {}
    for (m, d) in e:
        graph.setdefault(m, set()).add(d)
    against = []
    for (m, d), files in sorted(e.items()):
        bad = m in ORDER and d in ORDER and ORDER.index(d) > ORDER.index(m)
        if bad:
            against.append((m, d))
        print(f"{m} -> {d} ({len(files)} includes){'   AGAINST THE ORDER' if bad else ''}")
        if a.verbose or bad:
            for f in files:
                print(f"    {f}")
    cyc = cycles(graph)
    for c in cyc:
        print("cycle: " + " -> ".join(c))
    print(f"{len(e)} edges, {len(against)} against the order, {len(cyc)} cycles")
    return 1 if a.strict and (against or cyc) else 0


if __name__ == "__main__":
    sys.exit(main())
