#!/usr/bin/env python3
"""The README stays a guide, and every relative link of the documentation resolves.

    tools/check_docs.py [--root DIR]    check README.md and docs/*.md of the repository (or DIR)
    tools/check_docs.py --self-test     check that each rule flags a built-in bad page (negative controls)

Rules (each failure names the file, the line and the rule; exit 1 if any, 0 otherwise):
  - README.md has at most MAX_README_LINES lines, and no cell of a Markdown table in it is longer than
    MAX_CELL_CHARS characters (the detail belongs in docs/, the README links to it);
  - every relative link or image of README.md and docs/*.md, `[text](target)` outside code, points to a
    file or folder that exists, and a `#anchor` (alone, or after a Markdown file) to a heading of that
    page, by GitHub's rule: the heading's text, formatting removed, lower-cased, every character that is
    not a letter, digit, space, `-` or `_` dropped, spaces turned into `-`, and `-1`, `-2`, ... appended
    to repeats. Links with a scheme (https:, mailto:) are not checked.
Standard library only (run with /usr/bin/python3).
"""

import argparse
import os
import re
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _common  # noqa: E402

MAX_README_LINES = 250
MAX_CELL_CHARS = 300

FENCE = re.compile(r"^\s*(```+|~~~+)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
INLINE_CODE = re.compile(r"(`+)(.+?)\1")
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def prose_lines(text):
    """(line number, line) of the lines outside fenced code blocks."""
    fence = None
    for n, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line)
        if fence is None:
            if m:
                fence = m.group(1)[0]
                continue
            yield n, line
        elif m and m.group(1)[0] == fence:
            fence = None


def slug(heading_text):
    """GitHub's anchor of a heading (without the -N of repeats)."""
    t = INLINE_CODE.sub(lambda m: m.group(2), heading_text)
    t = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", t)     # a link's text stays
    t = re.sub(r"<[^>]+>", "", t)                          # inline HTML goes
    t = t.replace("*", "").strip().lower()
    t = "".join(c for c in t if c.isalnum() or c in " -_")
    return t.replace(" ", "-")


def anchors(text):
    out, seen = set(), {}
    for _, line in prose_lines(text):
        m = HEADING.match(line)
        if not m:
            continue
        s = slug(m.group(2))
        k = seen.get(s, 0)
        seen[s] = k + 1
        out.add(s if k == 0 else f"{s}-{k}")
    return out


def table_cells(line):
    """The cells of a Markdown table row (escaped pipes and pipes in code spans kept), or []."""
    if not line.lstrip().startswith("|"):
        return []
    cells, cur, i, code = [], [], 0, None
    s = line.strip()[1:]
    while i < len(s):
        c = s[i]
        if c == "\\" and i + 1 < len(s):
            cur.append(s[i:i + 2])
            i += 2
            continue
        if c == "`":
            j = i
            while j < len(s) and s[j] == "`":
                j += 1
            ticks = s[i:j]
            code = None if code == ticks else (ticks if code is None else code)
            cur.append(ticks)
            i = j
            continue
        if c == "|" and code is None:
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(c)
        i += 1
    if "".join(cur).strip():
        cells.append("".join(cur).strip())
    return cells


def check_readme_shape(path, text):
    problems = []
    lines = text.splitlines()
    if len(lines) > MAX_README_LINES:
        problems.append(f"{path}: {len(lines)} lines, more than {MAX_README_LINES}: move detail to docs/")
    for n, line in prose_lines(text):
        for c in table_cells(line):
            if len(c) > MAX_CELL_CHARS:
                problems.append(f"{path}:{n}: a table cell of {len(c)} characters, more than {MAX_CELL_CHARS}: "
                                f"{c[:60]}...")
    return problems


def check_links(path, text, root, anchor_cache):
    problems = []
    here = os.path.dirname(path)
    for n, line in prose_lines(text):
        line = INLINE_CODE.sub("", line)
        for m in LINK.finditer(line):
            target = m.group(1)
            if SCHEME.match(target):
                continue
            file_part, _, anchor = target.partition("#")
            dest = os.path.normpath(os.path.join(here, file_part)) if file_part else path
            rel = os.path.relpath(dest, root)
            if not os.path.exists(dest):
                problems.append(f"{os.path.relpath(path, root)}:{n}: link to {target}: {rel} does not exist")
                continue
            if anchor:
                if not dest.endswith(".md") or os.path.isdir(dest):
                    problems.append(f"{os.path.relpath(path, root)}:{n}: link to {target}: an anchor into a "
                                    f"file that is not a Markdown page")
                    continue
                if dest not in anchor_cache:
                    with open(dest, encoding="utf-8") as f:
                        anchor_cache[dest] = anchors(f.read())
                if anchor.lower() not in anchor_cache[dest]:
                    problems.append(f"{os.path.relpath(path, root)}:{n}: link to {target}: {rel} has no heading "
                                    f"with the anchor #{anchor}")
    return problems


def pages(root):
    out = [os.path.join(root, "README.md")]
    docs = os.path.join(root, "docs")
    if os.path.isdir(docs):
        out += sorted(os.path.join(docs, f) for f in os.listdir(docs) if f.endswith(".md"))
    return [p for p in out if os.path.isfile(p)]


def check(root):
    problems, cache = [], {}
    found = pages(root)
    if not any(os.path.basename(p) == "README.md" and os.path.dirname(p) == root for p in found):
        return [f"{root}: no README.md"], 0
    for p in found:
        with open(p, encoding="utf-8") as f:
            text = f.read()
        if p == os.path.join(root, "README.md"):
            problems += check_readme_shape("README.md", text)
        problems += check_links(p, text, root, cache)
    return problems, len(found)


def self_test():
    """Each rule must flag its bad page, and a good tree must pass: the checker cannot pass vacuously."""
    good_readme = "# t\n\n## Sec one\n\n| a | b |\n|---|---|\n| x | y |\n\n[d](docs/p.md#a-b) [s](#sec-one)\n"
    good_page = "# P\n\n## A `b`\n\n## A b\n\n[back](../README.md#t) [again](#a-b-1)\n```\n[no](nowhere.md)\n```\n"
    cases = {
        "good tree": (good_readme, good_page, None),
        "README too long": (good_readme + "x\n" * MAX_README_LINES, good_page, "lines, more than"),
        "README cell too long": (good_readme + "| " + "x" * (MAX_CELL_CHARS + 1) + " | y |\n", good_page,
                                 "a table cell of"),
        "missing file": (good_readme + "[m](docs/missing.md)\n", good_page, "does not exist"),
        "missing anchor": (good_readme, good_page + "[m](#no-such-heading)\n", "has no heading"),
        "anchor into another page": (good_readme + "[m](docs/p.md#sec-one)\n", good_page, "has no heading"),
    }
    failed = 0
    for name, (readme, page, expect) in cases.items():
        with tempfile.TemporaryDirectory() as d:
            os.makedirs(os.path.join(d, "docs"))
            _common.write_text(os.path.join(d, "README.md"), readme)
            _common.write_text(os.path.join(d, "docs", "p.md"), page)
            problems, _ = check(d)
        ok = (not problems) if expect is None else (len(problems) == 1 and expect in problems[0])
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {problems if problems else 'no problem found'}")
        failed += not ok
    print(f"check_docs self-test: {len(cases) - failed} of {len(cases)} cases as expected")
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                    help="the repository (default: this script's)")
    ap.add_argument("--self-test", action="store_true", help="run the built-in negative controls")
    a = ap.parse_args()
    if a.self_test:
        return self_test()
    root = os.path.abspath(a.root)
    problems, n = check(root)
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"check_docs: {len(problems)} problem(s) in {n} pages", file=sys.stderr)
        return 1
    print(f"check_docs: {n} pages: README.md within {MAX_README_LINES} lines and {MAX_CELL_CHARS}-character "
          f"cells, every relative link resolves", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
