#!/usr/bin/python3
"""Every public type of quadsim's headers has a doc comment (issue 16: "every public type gets a doc
comment saying what it is and its units").

    tools/check_doc_comments.py              list the types without one; exit 1 if there are any
    tools/check_doc_comments.py --self-test  run the checker on built-in snippets (one documented, one
                                             not, ...) and exit 1 unless it flags exactly the undocumented

A public type is a `struct`, `class`, `enum` or `enum class` *defined* (not forward-declared) in a header
under include/quadsim/, outside a `namespace detail` / `internal` block. It is documented when the
nearest line above it, skipping `template <...>` lines, is a comment (`///` or `//`), or when its own line
carries a `///<` comment. A comment for the whole file does not count: the type's own comment says what
it is and its units.
"""
import argparse
import pathlib
import re
import sys

TYPE = re.compile(r'^\s*(?:struct|class|enum\s+class|enum)\s+(?:\[\[[^\]]*\]\]\s*)?(\w+)\b')
NAMESPACE_OPEN = re.compile(r'^\s*namespace\s+(\w+)\s*\{')


def undocumented(text, name="<text>"):
    """(file, line, type) of every type defined in `text` without a comment above it."""
    lines = text.split("\n")
    found = []
    hidden_depth = None  # brace depth at which a detail/internal namespace opened
    depth = 0
    for i, line in enumerate(lines):
        code = line.split("//", 1)[0]
        ns = NAMESPACE_OPEN.match(code)
        if ns and hidden_depth is None and ns.group(1) in ("detail", "internal"):
            hidden_depth = depth
        m = TYPE.match(code)
        # A definition opens its body on this line or the next (`struct X\n{` is not our style but allowed).
        defines = m and ("{" in code or (";" not in code and i + 1 < len(lines) and lines[i + 1].strip().startswith("{")))
        if defines and hidden_depth is None and "///<" not in line:
            j = i - 1
            while j >= 0 and lines[j].strip().startswith("template"):
                j -= 1
            if j < 0 or not lines[j].strip().startswith("//"):
                found.append((name, i + 1, m.group(1)))
        depth += code.count("{") - code.count("}")
        if hidden_depth is not None and depth <= hidden_depth:
            hidden_depth = None
    return found


SELF_TEST = [
    ("/// A documented type.\nstruct A {\n  int x;\n};\n", []),
    ("struct B {\n  int x;\n};\n", ["B"]),
    ("// A documented enum.\nenum class C { X, Y };\n", []),
    ("enum class D { X, Y };\n", ["D"]),
    ("/// A documented template.\ntemplate <class T>\nclass E {\n};\n", []),
    ("template <class T>\nclass F {\n};\n", ["F"]),
    ("struct G;  // a forward declaration is not a definition\nclass H;\n", []),
    ("namespace detail {\nstruct I {\n};\n}  // namespace detail\nstruct J {\n};\n", ["J"]),
    ("/// Outer.\nstruct K {\n  struct L {\n    int x;\n  };\n};\n", ["L"]),
    ("/// Outer.\nstruct M {\n  /// Inner.\n  struct N {\n  };\n  enum class O { A };  ///< inline doc\n};\n", []),
    ("struct P\n{\n};\n", ["P"]),
]


def self_test():
    bad = 0
    for text, expected in SELF_TEST:
        got = [t for _, _, t in undocumented(text)]
        if got != expected:
            print(f"self-test: expected {expected}, got {got} for:\n{text}")
            bad += 1
    print(f"self-test: {len(SELF_TEST) - bad} of {len(SELF_TEST)} cases right")
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--self-test", action="store_true")
    ap.add_argument("--root", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parent.parent)
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    base = args.root / "include" / "quadsim"
    headers = sorted(base.rglob("*.hpp"))
    if not headers:
        print(f"no headers under {base}")
        return 1
    missing = []
    for f in headers:
        missing += undocumented(f.read_text(errors="replace"), str(f.relative_to(args.root)))
    for f, line, t in missing:
        print(f"{f}:{line}: {t} has no doc comment")
    print(f"{len(headers)} headers, {len(missing)} public types without a doc comment")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
