"""Hypothesis strategies that turn a valid wirecal input file into a malformed or odd one.

Every strategy draws ``(data: bytes, description: str)``: the mutated file and a short text
saying what was done (shown in a failure, so a reproducer can be rebuilt by hand).

CSV files: columns renamed / dropped / duplicated / reordered / added; cells emptied, made text,
NaN, inf, huge, negative, 1000x scaled; rows dropped, duplicated (same point id, other axes),
ragged; unit declarations missing / conflicting / wrong; encodings UTF-16, latin-1, BOM, NUL
bytes, CRLF, lone CR, invalid UTF-8. YAML/JSON files: values of the wrong type, missing and
extra keys, duplicate keys, anchors and aliases, deep nesting, numbers out of range, units
changed, syntax broken; plus the same encodings.
"""

from __future__ import annotations

import json
import re

import yaml
from hypothesis import strategies as st

# ---------------------------------------------------------------------------------------------
# CSV


class Csv:
    """A CSV as wirecal writes it: comment lines, a header, rows of cells (',' separated)."""

    def __init__(self, text: str):
        lines = text.splitlines()
        self.comments = [ln for ln in lines if ln.startswith("#")]
        body = [ln for ln in lines if not ln.startswith("#")]
        self.header = body[0].split(",")
        self.rows = [ln.split(",") for ln in body[1:] if ln]

    def text(self) -> str:
        lines = [*self.comments, ",".join(self.header), *(",".join(r) for r in self.rows)]
        return "\n".join(lines) + "\n"

    def col(self, name: str) -> int | None:
        return self.header.index(name) if name in self.header else None


def _num(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _fmt(v: float) -> str:
    return repr(float(v))


CELL_VALUES = [
    "",
    " ",
    "abc",
    "12.5deg",
    "1,5",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e400",
    "9" * 400,
    "0x10",
    "1_000",
    "1e-320",
    "--1",
    "+",
    "TRUE",
    "\t3",
    '"5"',
]

NUMERIC_EDITS = ["negate", "x1000", "x0.001", "+360", "+1e6", "x-1e9", "deg2rad", "zero"]


def _edit_number(v: float, how: str) -> float:
    return {
        "negate": -v,
        "x1000": v * 1000.0,
        "x0.001": v / 1000.0,
        "+360": v + 360.0,
        "+1e6": v + 1e6,
        "x-1e9": v * -1e9,
        "deg2rad": v * 0.017453292519943295,
        "zero": 0.0,
    }[how]


@st.composite
def csv_edit(draw, csv: Csv) -> str:
    """One edit of ``csv`` in place; returns its description."""
    n_cols, n_rows = len(csv.header), len(csv.rows)
    kind = draw(
        st.sampled_from(
            [
                "rename",
                "drop",
                "duplicate",
                "duplicate-different",
                "reorder",
                "extra-column",
                "cell",
                "cell",
                "cell",
                "cell-number",
                "column-number",
                "drop-rows",
                "duplicate-row",
                "same-point-other-axes",
                "ragged-row",
                "blank-lines",
                "units",
                "units",
                "semicolon",
            ]
        )
    )
    c = draw(st.integers(0, n_cols - 1))
    name = csv.header[c]
    if kind == "rename":
        new = draw(
            st.sampled_from(
                [
                    name.upper(),
                    f" {name}",
                    f"{name} ",
                    name + "_",
                    name[:-1],
                    "",
                    "x",
                    "q1",
                    "w1",
                    "point",
                    "split",
                    "µ" + name,
                    "col with space",
                ]
            )
        )
        csv.header[c] = new
        return f"column {name!r} renamed to {new!r}"
    if kind == "drop":
        del csv.header[c]
        for r in csv.rows:
            if c < len(r):
                del r[c]
        return f"column {name!r} dropped"
    if kind in ("duplicate", "duplicate-different"):
        csv.header.append(name)
        for r in csv.rows:
            v = r[c] if c < len(r) else ""
            if kind == "duplicate-different" and _num(v) is not None:
                v = _fmt(_num(v) + 1.0)
            r.append(v)
        return f"column {name!r} duplicated" + (" with other values" if "diff" in kind else "")
    if kind == "reorder":
        perm = draw(st.permutations(range(n_cols)))
        csv.header[:] = [csv.header[i] for i in perm]
        for r in csv.rows:
            if len(r) == n_cols:
                r[:] = [r[i] for i in perm]
        return f"columns reordered {list(perm)}"
    if kind == "extra-column":
        new = draw(st.sampled_from(["extra", "temperature", "x_dif", "time", "rx", "z", "w9"]))
        val = draw(st.sampled_from(["1.0", "", "abc", "nan"]))
        csv.header.append(new)
        for r in csv.rows:
            r.append(val)
        return f"extra column {new!r} = {val!r}"
    if kind == "cell" and n_rows:
        i = draw(st.integers(0, n_rows - 1))
        val = draw(st.sampled_from(CELL_VALUES))
        if c < len(csv.rows[i]):
            csv.rows[i][c] = val
        return f"cell row {i} column {name!r} = {val!r}"
    if kind == "cell-number" and n_rows:
        i = draw(st.integers(0, n_rows - 1))
        how = draw(st.sampled_from(NUMERIC_EDITS))
        v = _num(csv.rows[i][c]) if c < len(csv.rows[i]) else None
        if v is not None:
            csv.rows[i][c] = _fmt(_edit_number(v, how))
        return f"cell row {i} column {name!r} {how}"
    if kind == "column-number":
        how = draw(st.sampled_from(NUMERIC_EDITS))
        for r in csv.rows:
            v = _num(r[c]) if c < len(r) else None
            if v is not None:
                r[c] = _fmt(_edit_number(v, how))
        return f"column {name!r} {how}"
    if kind == "drop-rows":
        keep = draw(st.integers(0, min(3, n_rows)))
        del csv.rows[keep:]
        return f"only {keep} data rows kept"
    if kind == "duplicate-row" and csv.rows:
        i = draw(st.integers(0, len(csv.rows) - 1))
        csv.rows.insert(i, list(csv.rows[i]))
        return f"row {i} duplicated"
    if kind == "same-point-other-axes" and csv.rows:
        # the rows as they are now (an earlier edit of this variant may have dropped some)
        i = draw(st.integers(0, len(csv.rows) - 1))
        row = list(csv.rows[i])
        other = csv.rows[(i + 1) % len(csv.rows)]
        p = csv.col("point")
        for k, h in enumerate(csv.header):
            if re.fullmatch(r"q\d+", h) and k < len(row) and k < len(other):
                row[k] = other[k]
        csv.rows.append(row)
        pid = row[p] if p is not None and p < len(row) else "-"  # a ragged row may lack it
        return f"row {i} repeated (point id {pid}) with other axes"
    if kind == "ragged-row" and csv.rows:
        i = draw(st.integers(0, len(csv.rows) - 1))
        if draw(st.booleans()):
            csv.rows[i] = csv.rows[i][:-1]
            return f"row {i} one cell short"
        csv.rows[i] = [*csv.rows[i], "7"]
        return f"row {i} one cell too many"
    if kind == "blank-lines" and n_rows:
        i = draw(st.integers(0, n_rows - 1))
        csv.rows.insert(i, [""])
        csv.rows.insert(i, ["   "])
        return f"blank lines before row {i}"
    if kind == "units":
        decl = draw(
            st.sampled_from(
                [
                    None,
                    "# length_unit: m, angle_unit: deg",
                    "# length_unit: mm, angle_unit: rad",
                    "# length_unit: m, angle_unit: rad",
                    "# length_unit: inch, angle_unit: deg",
                    "# length_unit: mm, angle_unit: grad",
                    "# length_unit: mm",
                    "# angle_unit: deg",
                    "# length_unit mm angle_unit deg",
                    "# length_unit: mm, length_unit: m, angle_unit: deg",
                    "# LENGTH_UNIT: MM, ANGLE_UNIT: DEG",
                    "# length_unit: , angle_unit: ",
                ]
            )
        )
        how = draw(st.sampled_from(["replace", "add-conflicting"]))
        if how == "replace" or decl is None:
            csv.comments = [] if decl is None else [decl]
            return f"unit declaration -> {decl!r}"
        csv.comments.append(decl)
        return f"second unit declaration {decl!r}"
    if kind == "semicolon":
        # keep the content, change the separator of one row only
        if n_rows:
            i = draw(st.integers(0, n_rows - 1))
            csv.rows[i] = [";".join(csv.rows[i])]
            return f"row {i} separated by ';'"
    return "no-op"


def encode(text: str, how: str) -> bytes:
    if how == "utf-8":
        return text.encode("utf-8")
    if how == "utf-8-bom":
        return b"\xef\xbb\xbf" + text.encode("utf-8")
    if how == "utf-16":
        return text.encode("utf-16")
    if how == "utf-16-le":
        return text.encode("utf-16-le")
    if how == "latin-1":
        # a degree sign in the first comment makes the file non-UTF-8
        return ("# measured in °C room\n" + text).encode("latin-1", "replace")
    if how == "crlf":
        return text.replace("\n", "\r\n").encode("utf-8")
    if how == "cr":
        return text.replace("\n", "\r").encode("utf-8")
    if how == "nul":
        b = text.encode("utf-8")
        k = len(b) // 2
        return b[:k] + b"\x00\x00" + b[k:]
    if how == "invalid-utf8":
        b = text.encode("utf-8")
        k = len(b) // 3
        return b[:k] + b"\xff\xfe\xc3" + b[k:]
    if how == "truncated":
        b = text.encode("utf-8")
        return b[: len(b) * 2 // 3]
    if how == "empty":
        return b""
    raise ValueError(how)


ENCODINGS = [
    "utf-8-bom",
    "utf-16",
    "utf-16-le",
    "latin-1",
    "crlf",
    "cr",
    "nul",
    "invalid-utf8",
    "truncated",
    "empty",
]


@st.composite
def mutated_csv(draw, seed_text: str):
    """1-3 edits of the seed CSV, then (sometimes) a different encoding."""
    csv = Csv(seed_text)
    notes = [draw(csv_edit(csv)) for _ in range(draw(st.integers(1, 3)))]
    how = draw(st.sampled_from(["utf-8"] * 6 + ENCODINGS))
    if how != "utf-8":
        notes.append(f"encoded {how}")
    return encode(csv.text(), how), "; ".join(notes)


# ---------------------------------------------------------------------------------------------
# YAML and JSON trees


def _paths(obj, prefix=()):
    """Every (path, value) of a loaded YAML/JSON tree, containers included."""
    yield prefix, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, (*prefix, i))


def _get(obj, path):
    for k in path:
        obj = obj[k]
    return obj


VALUE_REPLACEMENTS = [
    None,
    "",
    "abc",
    "12 mm",
    True,
    [],
    {},
    [1, 2],
    {"a": 1},
    float("nan"),
    float("inf"),
    -float("inf"),
    10**400,
    -1,
    0,
    1e308,
    "1e400",
    ".nan",
]

TYPO_KEYS = ["limts", "lenght_unit", "joint", "anchr", "extra", "Name", "a ", "tolerance"]


def _scale(v, how):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return v
    return {"x1000": v * 1000, "x0.001": v / 1000, "negate": -v, "+1e6": v + 1e6}[how]


@st.composite
def tree_edit(draw, tree) -> str:
    """One edit of a loaded YAML/JSON tree in place (the root stays a mapping)."""
    paths = [p for p, _ in _paths(tree) if p]
    path = draw(st.sampled_from(paths))
    parent, key = _get(tree, path[:-1]), path[-1]
    where = ".".join(map(str, path))
    kind = draw(
        st.sampled_from(["delete", "replace", "replace", "scale", "extra-key", "rename", "list"])
    )
    if kind == "delete":
        del parent[key]
        return f"{where} deleted"
    if kind == "replace":
        val = draw(st.sampled_from(VALUE_REPLACEMENTS))
        parent[key] = val
        return f"{where} = {val!r}"[:120]
    if kind == "scale":
        how = draw(st.sampled_from(["x1000", "x0.001", "negate", "+1e6"]))
        value = parent[key]
        if isinstance(value, list):
            parent[key] = [_scale(v, how) for v in value]
        else:
            parent[key] = _scale(value, how)
        return f"{where} {how}"
    if kind == "extra-key":
        target = parent if isinstance(parent, dict) else tree
        new = draw(st.sampled_from(TYPO_KEYS))
        target[new] = draw(st.sampled_from([1, "x", [0, 0]]))
        return f"extra key {new!r} beside {where}"
    if kind == "rename" and isinstance(parent, dict):
        new = draw(st.sampled_from([str(key).upper(), f"{key}s", str(key)[:-1] or "k", "x"]))
        parent[new] = parent.pop(key)
        return f"key {where} renamed {new!r}"
    if kind == "list":
        value = parent[key]
        if isinstance(value, list) and value:
            how = draw(st.sampled_from(["drop-first", "duplicate-last", "empty", "append-null"]))
            if how == "drop-first":
                value.pop(0)
            elif how == "duplicate-last":
                value.append(json.loads(json.dumps(value[-1])))
            elif how == "empty":
                value.clear()
            else:
                value.append(None)
            return f"list {where} {how}"
    return "no-op"


def dump_yaml(tree) -> str:
    return yaml.safe_dump(tree, sort_keys=False, allow_unicode=True, default_flow_style=None)


UNIT_LINES = {
    "length_unit": ["m", "inch", "", "MM", "µm"],
    "angle_unit": ["rad", "grad", "", "DEG"],
}


@st.composite
def yaml_text_edit(draw, text: str) -> tuple[str, str]:
    """Edits that a tree cannot express: duplicate keys, aliases, nesting, syntax."""
    kind = draw(
        st.sampled_from(
            [
                "duplicate-top-key",
                "duplicate-inner-key",
                "alias",
                "laughs",
                "nesting",
                "syntax",
                "tab",
                "root-type",
                "unit",
                "big-int",
                "merge-key",
            ]
        )
    )
    lines = text.splitlines()
    if kind == "duplicate-top-key":
        keys = [ln.split(":")[0] for ln in lines if re.match(r"^[a-z_]+:", ln)]
        k = draw(st.sampled_from(keys))
        return f"{text}\n{k}: 0\n", f"duplicate top-level key {k!r}"
    if kind == "duplicate-inner-key":
        # '{name: base, a: 0, ...}' flow mappings and 'a: 12' block lines inside lists
        for i, ln in enumerate(lines):
            m = re.match(r"^(\s+-?\s*)([a-z_]+): (.+)$", ln)
            if m and draw(st.booleans()):
                indent = " " * len(m.group(1))
                lines.insert(i + 1, f"{indent}{m.group(2)}: -999")
                return "\n".join(lines) + "\n", f"duplicate key {m.group(2)!r} after line {i + 1}"
            m = re.search(r"\{(\w+): [^,}]+", ln)
            if m and draw(st.booleans()):
                lines[i] = ln.replace("{", "{" + m.group(1) + ": -999, ", 1)
                return "\n".join(lines) + "\n", f"duplicate flow key {m.group(1)!r} line {i + 1}"
        return f"{text}\nname: dup\n", "duplicate key 'name'"
    if kind == "alias":
        return (
            f"_anchor: &a [1, 2, 3]\n{text}\nextra_alias: *a\n",
            "anchor and alias in extra keys",
        )
    if kind == "laughs":
        depth = draw(st.integers(2, 6))
        out = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
        for d in range(1, depth + 1):
            refs = ", ".join([f"*l{d - 1}"] * 8)
            out.append(f"l{d}: &l{d} [{refs}]")
        return "\n".join(out) + "\n" + text, f"alias expansion 8^{depth + 1} nodes"
    if kind == "nesting":
        depth = draw(st.sampled_from([50, 500, 5000]))
        return f"{text}\ndeep: {'[' * depth}{']' * depth}\n", f"nesting depth {depth}"
    if kind == "syntax":
        how = draw(st.sampled_from(["unclosed", "colon", "indent", "quote"]))
        bad = {
            "unclosed": "joints: [{name: a, a: 1",
            "colon": "name: a: b: c",
            "indent": "  misindented: 1\n bad: 2",
            "quote": "name: 'unterminated",
        }[how]
        return f"{text}\n{bad}\n", f"YAML syntax error ({how})"
    if kind == "tab":
        return text.replace("  ", "\t", 3), "tabs in indentation"
    if kind == "root-type":
        root = draw(st.sampled_from(["- a\n- b\n", "42\n", "'just a string'\n", "~\n", ""]))
        return root, f"root is {root.strip()!r}"
    if kind == "unit":
        key = draw(st.sampled_from(sorted(UNIT_LINES)))
        val = draw(st.sampled_from(UNIT_LINES[key]))
        new, n = re.subn(rf"(?m)^{key}:.*$", f"{key}: {val}", text)
        if n == 0:
            new = f"{key}: {val}\n{text}"
        return new, f"{key} -> {val!r}"
    if kind == "big-int":
        digits = "9" * 400
        new, n = re.subn(r"(?m)^(\s*-?\s*\{?[a-z_]*a): [-0-9.]+", rf"\1: {digits}", text, count=1)
        return (new if n else f"{text}\nbig: {digits}\n"), "a 400-digit integer"
    if kind == "merge-key":
        return f"_base: &b {{a: 1}}\n{text}\nmerged: {{<<: *b, c: 2}}\n", "merge key '<<'"
    return text, "no-op"


@st.composite
def mutated_yaml(draw, seed_text: str):
    """Tree edits or text edits of a YAML seed, then (sometimes) another encoding."""
    notes = []
    if draw(st.booleans()):
        tree = yaml.safe_load(seed_text)
        notes = [draw(tree_edit(tree)) for _ in range(draw(st.integers(1, 3)))]
        text = dump_yaml(tree)
    else:
        text, note = draw(yaml_text_edit(seed_text))
        notes = [note]
    how = draw(st.sampled_from(["utf-8"] * 8 + ENCODINGS))
    if how != "utf-8":
        notes.append(f"encoded {how}")
    return encode(text, how), "; ".join(notes)


@st.composite
def mutated_json(draw, seed_text: str):
    """Tree edits of a JSON seed (dumped with NaN allowed), or raw-text damage."""
    tree = json.loads(seed_text)
    kind = draw(st.sampled_from(["tree", "tree", "tree", "text"]))
    if kind == "tree":
        notes = [draw(tree_edit(tree)) for _ in range(draw(st.integers(1, 3)))]
        try:
            text = json.dumps(tree)
        except (ValueError, OverflowError):
            text = json.dumps(tree, default=str)
    else:
        how = draw(st.sampled_from(["duplicate-key", "nesting", "nan", "trailing", "yaml"]))
        text = {
            "duplicate-key": seed_text.replace("{", '{"format": "other", ', 1),
            "nesting": seed_text.rstrip()[:-1] + ', "deep": ' + "[" * 5000 + "]" * 5000 + "}",
            "nan": seed_text.replace('"n_poses": ', '"n_poses": NaN, "x": ', 1),
            "trailing": seed_text + "\n{}",
            "yaml": dump_yaml(tree),
        }[how]
        notes = [f"JSON text {how}"]
    how = draw(st.sampled_from(["utf-8"] * 8 + ENCODINGS))
    if how != "utf-8":
        notes.append(f"encoded {how}")
    return encode(text, how), "; ".join(notes)
