#!/usr/bin/env python3
"""Assemble configs/schema/quadsim.config.schema.json from its parts.

    tools/build_schema.py            write the assembled schema (atomically)
    tools/build_schema.py --check    exit 1 if the checked-in schema differs from what the parts give

The shipped schema stays one self-contained file (editors are pointed at it), but no shared file lists
a controller's keys by hand: each controller's block is its own fragment,
configs/schema/controllers/<type>.schema.json, and everything else is the base,
configs/schema/quadsim.config.base.json. The base holds a placeholder at $defs/controller,
{"$comment": ..., "oneOf": []}, which becomes {"oneOf": [fragment, ...]} with the fragments sorted by
file name, so the output does not depend on directory order. A fragment's "$ref"s point into the
assembled file ("#/$defs/rate_hz" is the base's). Run it after adding or editing a fragment or the
base; a ctest runs --check. Standard library only (run with /usr/bin/python3).
"""

import argparse
import difflib
import json
import os
import sys

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__
import _common  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMA_DIR = os.path.join("configs", "schema")
BASE = os.path.join(SCHEMA_DIR, "quadsim.config.base.json")
FRAGMENT_DIR = os.path.join(SCHEMA_DIR, "controllers")
FRAGMENT_SUFFIX = ".schema.json"
OUTPUT = os.path.join(SCHEMA_DIR, "quadsim.config.schema.json")


class PartError(Exception):
    """A part is malformed; the message names the file."""


def load_json(path):
    """A part, `path` relative to the repository (named so in messages)."""
    try:
        return _common.load_json(os.path.join(ROOT, path), "schema part", require_object=False, shown=path)
    except _common.InputError as e:
        raise PartError(str(e)) from None


def refs(node):
    if isinstance(node, dict):
        if isinstance(node.get("$ref"), str):
            yield node["$ref"]
        for v in node.values():
            yield from refs(v)
    elif isinstance(node, list):
        for v in node:
            yield from refs(v)


def load_fragment(name, defs):
    """A controller's schema: an object schema whose `type` is the file's stem, required, and closed."""
    path = os.path.join(FRAGMENT_DIR, name)
    spelling = name[: -len(FRAGMENT_SUFFIX)]
    frag = load_json(path)
    if not isinstance(frag, dict) or frag.get("type") != "object":
        raise PartError(f'{path}: must be a JSON object schema with "type": "object"')
    props = frag.get("properties")
    if not isinstance(props, dict):
        raise PartError(f'{path}: needs a "properties" object (the controller\'s keys)')
    # oneOf picks the branch by `type`: each branch must accept exactly its own spelling, and demand it.
    if props.get("type") != {"enum": [spelling]}:
        raise PartError(f'{path}: properties.type must be {{"enum": ["{spelling}"]}} (the file name is the '
                        f"controller.type spelling), found {json.dumps(props.get('type'))}")
    if "type" not in frag.get("required", []):
        raise PartError(f'{path}: "required" must list "type"')
    # The parser rejects unknown keys everywhere; the schema must too.
    if frag.get("additionalProperties") is not False:
        raise PartError(f'{path}: needs "additionalProperties": false')
    # Caught here rather than by an editor silently ignoring a dangling reference.
    for ref in refs(frag):
        if not (ref.startswith("#/$defs/") and ref[len("#/$defs/"):] in defs):
            raise PartError(f'{path}: "$ref": "{ref}" is not a "#/$defs/NAME" of {BASE}')
    return frag


def assemble():
    base = load_json(BASE)
    defs = base.get("$defs") if isinstance(base, dict) else None
    placeholder = defs.get("controller") if isinstance(defs, dict) else None
    if not isinstance(placeholder, dict) or placeholder.get("oneOf") != []:
        raise PartError(f'{BASE}: $defs/controller must be the placeholder {{"$comment": ..., "oneOf": []}}')
    try:
        names = sorted(n for n in os.listdir(os.path.join(ROOT, FRAGMENT_DIR)) if n.endswith(FRAGMENT_SUFFIX))
    except OSError as e:
        raise PartError(f"{FRAGMENT_DIR}: cannot list: {e.strerror}") from None
    if not names:
        raise PartError(f"{FRAGMENT_DIR}: no *{FRAGMENT_SUFFIX} fragments")
    # Replacing the value keeps $defs' key order, so the output matches the layout of the base.
    defs["controller"] = {"oneOf": [load_fragment(n, defs) for n in names]}
    # The same layout json.dump has always given this file, so hand edits of the past diff cleanly.
    return json.dumps(base, indent=2) + "\n"


def write_atomically(path, text):
    """Temp file in the same directory, then rename: a reader never sees half a schema."""
    _common.write_text(os.path.join(ROOT, path), text, prefix=".build_schema.")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="do not write; fail if the checked-in schema is not what the parts give")
    args = ap.parse_args()
    try:
        text = assemble()
    except PartError as e:
        print(f"build_schema: {e}", file=sys.stderr)
        return 2
    if not args.check:
        write_atomically(OUTPUT, text)
        print(f"build_schema: wrote {OUTPUT}", file=sys.stderr)
        return 0
    try:
        with open(os.path.join(ROOT, OUTPUT), encoding="utf-8") as f:
            current = f.read()
    except OSError as e:
        current = ""
        print(f"build_schema: {OUTPUT}: cannot read: {e.strerror}", file=sys.stderr)
    if current == text:
        print(f"build_schema: {OUTPUT} is up to date with its parts", file=sys.stderr)
        return 0
    diff = list(difflib.unified_diff(current.splitlines(), text.splitlines(),
                                     f"{OUTPUT} (checked in)", f"{OUTPUT} (from the parts)", lineterm=""))
    print("\n".join(diff[:80] + ([f"... ({len(diff) - 80} more diff lines)"] if len(diff) > 80 else [])),
          file=sys.stderr)
    print(f"build_schema: {OUTPUT} is not what {BASE} and {FRAGMENT_DIR}/*{FRAGMENT_SUFFIX} give: "
          f"run tools/build_schema.py", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
