#!/usr/bin/env python3
"""Generate docs/configuration.md from the configuration's JSON schema.

    tools/gen_config_docs.py            write docs/configuration.md (atomically)
    tools/gen_config_docs.py --check    exit 1 if docs/configuration.md is not what the schema gives
    tools/gen_config_docs.py --check-defaults QUADSIM
                                        exit 1 if a `default` of the schema is not what the parser fills in

The page is the hand-written docs/configuration.intro.md (the prose that is not about one key),
then one section per top-level key of configs/schema/quadsim.config.schema.json, in the schema's
order, each a table of key path, type, default, allowed values and description, taken from the
schema's `type`, `default`, `enum` / `minimum` / `maximum` / `minItems` / `maxItems` and
`description`. "$ref"s are followed. A "oneOf" whose branches are objects told apart by keys with a
single allowed value (controller.type, reference.type, simulation.integrator's type and method)
becomes one sub-section per branch; any other "oneOf" is listed as its alternatives, and the keys
of its object alternatives are listed under the same path. Then the rules the schema cannot express
(its top-level description).

--check-defaults runs `QUADSIM config show` on small configs (each controller, each reference and
integrator form) and compares every schema `default` on the resolved config's path with the value the
parser filled in: the page shows the schema's defaults, so they must be the parser's. A default the
resolved config does not show (a key it leaves out) is listed as unchecked. Run it after editing the schema's parts (and tools/build_schema.py);
a ctest runs --check. Standard library only (run with /usr/bin/python3).
"""

import argparse
import difflib
import json
import os
import sys
import tempfile

import _common

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMA = os.path.join("configs", "schema", "quadsim.config.schema.json")
INTRO = os.path.join("docs", "configuration.intro.md")
OUTPUT = os.path.join("docs", "configuration.md")


PLURAL = {"number": "numbers", "integer": "integers", "string": "strings", "boolean": "booleans"}


class SchemaError(Exception):
    """The schema uses something this generator cannot render; the message names the place."""


def fmt_value(v):
    """A JSON value as it is written in a config: `2.5`, `"ideal"`, `[0, 0, 0]`."""
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        v = int(v)
    text = json.dumps(v, ensure_ascii=False, separators=(", ", ": "))
    return f"`{text}`"


def cell(text):
    """A Markdown table cell: pipes escaped, no line breaks."""
    return str(text).replace("|", "\\|").replace("\n", " ").strip()


class Generator:
    def __init__(self, schema):
        self.schema = schema

    def resolve(self, node, where):
        """The node with its "$ref" followed; the referring node's own keywords win (description)."""
        seen = set()
        while isinstance(node, dict) and "$ref" in node:
            ref = node["$ref"]
            if not ref.startswith("#/$defs/") or ref in seen:
                raise SchemaError(f"{where}: unsupported or circular $ref {ref}")
            seen.add(ref)
            target = self.schema.get("$defs", {}).get(ref[len("#/$defs/"):])
            if target is None:
                raise SchemaError(f"{where}: dangling $ref {ref}")
            merged = dict(target)
            merged.update({k: v for k, v in node.items() if k != "$ref"})
            node = merged
        return node

    # -- one key's columns ----------------------------------------------------------------------

    def type_text(self, s, where):
        s = self.resolve(s, where)
        if "enum" in s:
            return "string" if all(isinstance(x, str) for x in s["enum"]) else "value"
        if "oneOf" in s and self.discriminator(s["oneOf"], where):
            return "object"
        if "oneOf" in s:
            alts = []
            for b in s["oneOf"]:
                t = self.type_text(b, where)
                rb = self.resolve(b, where)
                if t == "object" and rb.get("required"):
                    t = "object with " + ", ".join(rb["required"])
                if t not in alts:
                    alts.append(t)
            return " or ".join(alts)
        t = s.get("type")
        if t == "array":
            item = self.type_text(s.get("items", {}), where) if "items" in s else "value"
            lo, hi = s.get("minItems"), s.get("maxItems")
            items = PLURAL.get(item, item + " values")
            if lo is not None and lo == hi:
                return f"array of {lo} {items}"
            if lo is not None and hi is None:
                return f"array of ≥ {lo} {items}"
            return f"array of {items}"
        if t is None:
            return "any"
        return t

    def range_text(self, s, where):
        s = self.resolve(s, where)
        parts = []
        if "enum" in s:
            parts.append(" | ".join(fmt_value(x) for x in s["enum"]))
        for key, op in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")):
            if key in s:
                parts.append(f"{op} {fmt_value(s[key]).strip('`')}")
        if s.get("type") == "array" and "items" in s:
            inner = self.range_text(s["items"], where)
            if inner:
                parts.append(f"each {inner}")
        if "oneOf" in s:
            alts = [self.range_text(b, where) for b in s["oneOf"]]
            alts = [a for a in alts if a]
            if alts:
                parts.append("; ".join(alts))
        return ", ".join(parts)

    # -- walking --------------------------------------------------------------------------------

    def single_valued(self, obj, where):
        """The (key, value) pairs of an object schema's keys that allow exactly one value."""
        out = []
        for k, p in obj.get("properties", {}).items():
            p = self.resolve(p, f"{where}/{k}")
            if isinstance(p.get("enum"), list) and len(p["enum"]) == 1:
                out.append((k, p["enum"][0]))
        return tuple(out)

    def discriminator(self, branches, where):
        """(objects, labels) when the branches are objects told apart by single-valued keys, else None."""
        objs = [self.resolve(b, where) for b in branches]
        if not objs or any(o.get("type") != "object" or "properties" not in o for o in objs):
            return None
        labels = [self.single_valued(o, where) for o in objs]
        if not all(labels) or len(set(labels)) != len(labels):
            return None
        return objs, labels

    def rows(self, path, s, required, where, sections):
        """Table rows for `path` and the keys under it; discriminated oneOfs go to `sections`."""
        s = self.resolve(s, where)
        out = []
        disc = self.discriminator(s["oneOf"], where) if "oneOf" in s else None
        if disc:
            objs, labels = disc
            keys = []
            for label in labels:
                keys += [k for k, _ in label if k not in keys]
            choice = " and ".join(f"`{path}.{k}`" for k in keys)
            out.append(self.row(path, s, required, where,
                                extra=f"One of the forms below, chosen by {choice}."))
            for obj, label in zip(objs, labels):
                title = ", ".join(f'`{k}: {json.dumps(v)}`' for k, v in label)
                sections.append((path, title, obj))
            return out
        out.append(self.row(path, s, required, where))
        if s.get("type") == "object" and "properties" in s:
            out.extend(self.object_rows(path, s, where, sections))
        elif "oneOf" in s:
            for b in s["oneOf"]:
                b = self.resolve(b, where)
                if b.get("type") == "object" and "properties" in b:
                    out.extend(self.object_rows(path, b, where, sections))
        return out

    def object_rows(self, path, s, where, sections, skip=()):
        out = []
        req = set(s.get("required", []))
        for k, sub in s["properties"].items():
            if k in skip:
                continue
            out.extend(self.rows(f"{path}.{k}" if path else k, sub, k in req, f"{where}/{k}", sections))
        return out

    def row(self, path, s, required, where, extra=""):
        default = "required" if required else (fmt_value(s["default"]) if "default" in s else "")
        desc = s.get("description", "")
        if extra:
            desc = (desc + " " if desc else "") + extra
        return f"| `{path}` | {cell(self.type_text(s, where))} | {cell(default)} | " \
               f"{cell(self.range_text(s, where))} | {cell(desc)} |"

    def table(self, rows):
        return ["| key | type | default | allowed | description |", "|---|---|---|---|---|"] + rows

    def section(self, level, title, head, rows_fn):
        sections = []
        rows = rows_fn(sections)
        lines = [f"{'#' * level} {title}", ""] + ([head, ""] if head else []) + self.table(rows) + [""]
        while sections:
            path, label, obj = sections.pop(0)
            more = []
            keys = [k for k, _ in self.single_valued(obj, path)]
            sub_rows = self.object_rows(path, obj, path, more, skip=keys)
            lines += [f"{'#' * (level + 1)} `{path}` with {label}", ""]
            if obj.get("description"):
                lines += [obj["description"], ""]
            lines += self.table(sub_rows) + [""]
            sections = more + sections
        return lines

    def page(self, intro):
        s = self.schema
        lines = [intro.rstrip("\n"), "",
                 "<!-- Generated by tools/gen_config_docs.py from " + SCHEMA.replace(os.sep, "/") +
                 " and " + INTRO.replace(os.sep, "/") + ": edit those, then run the tool"
                 " (a ctest fails while this page is stale). -->", ""]
        req = set(s.get("required", []))
        for k, sub in s.get("properties", {}).items():
            if k in ("$schema", "description"):
                continue
            node = self.resolve(sub, f"#/properties/{k}")
            head = node.get("description", "") if node.get("type") == "object" else ""
            lines += self.section(2, f"`{k}`", head, lambda secs, k=k, sub=sub: self.rows(
                k, sub, k in req, f"#/properties/{k}", secs))
        lines += ["## Rules the schema cannot express", "",
                  "The parser (`src/io/config.cpp`) also enforces these; `quadsim config validate` checks them:", ""]
        desc = s.get("description", "")
        marker = "JSON Schema cannot express:"
        rules = desc.split(marker, 1)[1] if marker in desc else desc
        for r in [x.strip().rstrip(".") for x in rules.split(";") if x.strip()]:
            lines.append(f"- {r}.")
        lines.append("")
        return "\n".join(lines)


# Small configs whose resolved form `config show` prints: together they reach each oneOf branch that has
# defaults (controllers, references, integrators). Each is the base with the overrides applied.
DEFAULT_PROBES = [
    {},
    {"controller": {"type": "lee"}},
    {"controller": {"type": "px4"}},
    {"simulation": {"integrator": {"type": "cvode", "method": "bdf"}}},
    {"simulation": {"integrator": {"type": "rk4"}}},
    {"reference": {"type": "velocity_steps", "levels": [[0, 0, 0]]}},
    {"reference": {"type": "sine_velocity", "amplitude": [1, 0, 0], "frequency_hz": 0.5}},
    {"vehicle": {"max_rotor_speed": 1250.0, "rotor_dynamics": {"time_constant_up": 0.02}}},
]
PROBE_BASE = {
    "vehicle": {"mass": 1.5, "inertia": [0.0181, 0.0181, 0.0362], "arm_length": 0.225,
                "thrust_coefficient": 1.031e-5, "torque_coefficient": 1.973e-6},
    "controller": {"type": "kang"},
}


def merged(base, over):
    """`base` with `over` merged in, object by object."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def default_mismatches(gen, node, value, path, out, unchecked, checked):
    """Compare the schema's defaults under `node` with the resolved `value` at `path`."""
    node = gen.resolve(node, path)
    if "oneOf" in node:
        disc = gen.discriminator(node["oneOf"], path)
        if disc and isinstance(value, dict):
            for obj, label in zip(*disc):
                if all(value.get(k) == v for k, v in label):
                    default_mismatches(gen, obj, value, path, out, unchecked, checked)
        elif isinstance(value, dict):
            for b in node["oneOf"]:
                b = gen.resolve(b, path)
                if b.get("type") == "object" and set(b.get("required", [])) <= set(value):
                    default_mismatches(gen, b, value, path, out, unchecked, checked)
        return
    for k, sub in node.get("properties", {}).items():
        p = f"{path}.{k}" if path else k
        rs = gen.resolve(sub, p)
        if isinstance(value, dict) and k in value:
            if "default" in rs:
                checked.add(p)
                if not same(rs["default"], value[k]):
                    out.append(f"{p}: the schema's default is {json.dumps(rs['default'])}, "
                               f"the parser fills in {json.dumps(value[k])}")
            default_mismatches(gen, sub, value[k], p, out, unchecked, checked)
        elif "default" in rs:
            unchecked.add(p)


def same(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return a == b or abs(a - b) <= 1e-12 * max(abs(a), abs(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


def check_defaults(quadsim):
    import subprocess
    schema = _common.load_json(os.path.join(ROOT, SCHEMA), "schema")
    gen = Generator(schema)
    problems, unchecked, checked = [], set(), set()
    with tempfile.TemporaryDirectory() as d:
        for i, over in enumerate(DEFAULT_PROBES):
            cfg = merged(PROBE_BASE, over)
            path = os.path.join(d, f"probe{i}.json")
            with open(path, "w", encoding="utf-8") as f:
                json.dump(cfg, f)
            p = subprocess.run([quadsim, "config", "show", path], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            if p.returncode != 0:
                problems.append(f"probe {json.dumps(over)}: quadsim config show exited {p.returncode}: "
                                f"{p.stderr.decode(errors='replace').strip()}")
                continue
            resolved = json.loads(p.stdout)
            miss, unch, seen = [], set(), set()
            default_mismatches(gen, schema, resolved, "", miss, unch, seen)
            problems += [f"probe {json.dumps(over)}: {m}" for m in miss]
            unchecked |= unch
            checked |= seen
    return problems, unchecked - checked, len(checked)


def generate():
    try:
        schema = _common.load_json(os.path.join(ROOT, SCHEMA), "schema", shown=SCHEMA)
    except _common.InputError as e:
        raise SchemaError(str(e)) from None
    try:
        with open(os.path.join(ROOT, INTRO), encoding="utf-8") as f:
            intro = f.read()
    except OSError as e:
        raise SchemaError(f"{INTRO}: cannot read: {e.strerror}") from None
    return Generator(schema).page(intro)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="do not write; fail if docs/configuration.md is not what the schema gives")
    ap.add_argument("--check-defaults", metavar="QUADSIM",
                    help="fail if a schema default differs from what QUADSIM config show fills in")
    args = ap.parse_args()
    if args.check_defaults:
        problems, unchecked, n_checked = check_defaults(args.check_defaults)
        for p in problems:
            print(f"gen_config_docs: {p}", file=sys.stderr)
        if unchecked:
            print("gen_config_docs: defaults not shown by any resolved config (unchecked): " +
                  ", ".join(sorted(unchecked)), file=sys.stderr)
        if problems:
            print(f"gen_config_docs: {len(problems)} schema default(s) differ from the parser's", file=sys.stderr)
            return 1
        print(f"gen_config_docs: all {n_checked} schema defaults the resolved configs show are the parser's",
              file=sys.stderr)
        return 0
    try:
        text = generate()
    except SchemaError as e:
        print(f"gen_config_docs: {e}", file=sys.stderr)
        return 2
    if not args.check:
        _common.write_text(os.path.join(ROOT, OUTPUT), text, prefix=".gen_config_docs.")
        print(f"gen_config_docs: wrote {OUTPUT}", file=sys.stderr)
        return 0
    try:
        with open(os.path.join(ROOT, OUTPUT), encoding="utf-8") as f:
            current = f.read()
    except OSError as e:
        current = ""
        print(f"gen_config_docs: {OUTPUT}: cannot read: {e.strerror}", file=sys.stderr)
    if current == text:
        print(f"gen_config_docs: {OUTPUT} is up to date with {SCHEMA}", file=sys.stderr)
        return 0
    diff = list(difflib.unified_diff(current.splitlines(), text.splitlines(),
                                     f"{OUTPUT} (checked in)", f"{OUTPUT} (from the schema)", lineterm=""))
    print("\n".join(diff[:60] + ([f"... ({len(diff) - 60} more diff lines)"] if len(diff) > 60 else [])),
          file=sys.stderr)
    print(f"gen_config_docs: {OUTPUT} is not what {SCHEMA} and {INTRO} give: run tools/gen_config_docs.py",
          file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
