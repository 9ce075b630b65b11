#!/usr/bin/env python3
"""Write the libFuzzer dictionary for the config parser: hand-written tokens plus every key and choice.

    tools/fuzz_dict.py --output BUILD_DIR/fuzz-config.dict

The keys and choices are not listed by hand (a new controller would otherwise need an edit here too):
every property name and every enum string of the assembled schema
configs/schema/quadsim.config.schema.json becomes a JSON-string token ("\\"kang\\"").
tests/fuzz/config.dict holds only the tokens no schema gives (JSON punctuation, numbers, escapes); a
token there that the schema also yields is an error, so the two lists stay disjoint. tools/fuzz.sh runs
this and hands the output to libFuzzer; a ctest runs it too. Standard library only.
"""

import argparse
import json
import os
import re
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMA = os.path.join("configs", "schema", "quadsim.config.schema.json")
HAND = os.path.join("tests", "fuzz", "config.dict")

# A libFuzzer dictionary entry: optional name=, then a double-quoted string with \\, \" and \xHH escapes.
ENTRY = re.compile(r'^(?:[A-Za-z0-9_]+=)?"((?:[^"\\]|\\\\|\\"|\\x[0-9A-Fa-f]{2})*)"$')


class DictError(Exception):
    """Bad input; the message names the file."""


def decode(body):
    out, i = bytearray(), 0
    while i < len(body):
        if body[i] == "\\":
            if body[i + 1] == "x":
                out.append(int(body[i + 2:i + 4], 16))
                i += 4
                continue
            out.append(ord(body[i + 1]))
            i += 2
            continue
        out.extend(body[i].encode("utf-8"))
        i += 1
    return bytes(out)


def encode(token):
    chars = []
    for b in token:
        if b in b'\\"':
            chars.append("\\" + chr(b))
        elif 0x20 <= b < 0x7F:
            chars.append(chr(b))
        else:
            chars.append(f"\\x{b:02X}")
    return '"' + "".join(chars) + '"'


def read_hand(path):
    """The hand-written lines (kept verbatim) and their tokens with line numbers."""
    try:
        with open(os.path.join(ROOT, path), encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise DictError(f"{path}: cannot read: {e.strerror}") from None
    tokens = {}
    for n, line in enumerate(lines, 1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        m = ENTRY.match(stripped)
        if not m:
            raise DictError(f"{path}:{n}: not a libFuzzer dictionary entry: {line}")
        tokens.setdefault(decode(m.group(1)), n)
    return lines, tokens


def schema_tokens(path):
    """Every property name and enum string in the schema, as the JSON string a config would spell."""
    try:
        with open(os.path.join(ROOT, path), encoding="utf-8") as f:
            schema = json.load(f)
    except OSError as e:
        raise DictError(f"{path}: cannot read: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise DictError(f"{path}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}") from None
    words = set()

    def walk(node):
        if isinstance(node, dict):
            if isinstance(node.get("properties"), dict):
                words.update(node["properties"])
            if isinstance(node.get("enum"), list):
                words.update(v for v in node["enum"] if isinstance(v, str))
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(schema)
    if not words:
        raise DictError(f"{path}: no properties or enum strings found")
    return {json.dumps(w, ensure_ascii=False).encode("utf-8") for w in words}


def write_atomically(path, text):
    """Temp file beside the target, then rename: libFuzzer never reads a half-written dictionary."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".fuzz_dict.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", required=True, help="dictionary to write (in the build directory)")
    args = ap.parse_args()
    try:
        lines, hand = read_hand(HAND)
        generated = schema_tokens(SCHEMA)
    except DictError as e:
        print(f"fuzz_dict: {e}", file=sys.stderr)
        return 2
    overlap = sorted(set(hand) & generated)
    if overlap:
        for t in overlap:
            print(f"fuzz_dict: {HAND}:{hand[t]}: {encode(t)} is a key or choice of {SCHEMA}, "
                  f"which this tool adds; remove it from the hand-written list", file=sys.stderr)
        return 1
    out = [f"# Generated by tools/fuzz_dict.py; do not edit. Hand-written tokens from {HAND}:"]
    out += lines
    out.append(f"# Every property name and enum string of {SCHEMA} ({len(generated)}):")
    out += [encode(t) for t in sorted(generated)]
    write_atomically(args.output, "\n".join(out) + "\n")
    print(f"fuzz_dict: wrote {args.output} ({len(hand)} hand-written + {len(generated)} schema tokens)",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
