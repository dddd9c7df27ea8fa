"""Bounded parsing of the YAML and JSON files wirecal reads.

Every file is read as bytes up to a size cap, decoded as UTF-8 (a byte-order mark is
accepted, UTF-16/32 with a BOM too), then parsed with limits that keep memory and time
bounded whatever the file holds:

* YAML: nesting depth at most :data:`MAX_DEPTH`; the document *expanded* (each alias counted
  as a copy of what it refers to) at most :data:`MAX_NODES` nodes, so a "billion laughs" file
  stops at the alias that crosses the budget; recursive aliases, duplicate mapping keys,
  integers of more than :data:`MAX_INT_DIGITS` digits, numbers that overflow to infinity
  (``1e400``; ``.inf`` written as such is kept), zero-padded integers (YAML 1.1 reads
  ``0425`` as octal 277) and tags other than plain scalars, lists and mappings are refused.
  Dates stay text. ``1e3`` is a number (YAML 1.1 would read text).
* JSON: depth, integer digits, ``NaN``/``Infinity`` and duplicate keys likewise.

Errors are one-line :class:`~wirecal._errors.FileFormatError` naming the file, the line and
the column (both 1-based).
"""

from __future__ import annotations

import codecs
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from wirecal._errors import FileFormatError

MAX_YAML_BYTES = 1 << 20  # robot, rig and mapping files are a few kB
MAX_JSON_BYTES = 128 << 20  # result files with per-pose details (200 000 rows: ~55 MB)
MAX_DEPTH = 32
MAX_NODES = 20_000  # a calibrated robot file has a few hundred
MAX_INT_DIGITS = 20
FAST = True  # use libyaml's parser when available (False: PyYAML's pure-Python one)

Marks = Mapping[tuple[Any, ...], tuple[int, int, int, int]]
"""Path in the document (keys and list indices) → (key line, key column, value line, value
column), 1-based; for list items the key position is the item's."""

_T = "tag:yaml.org,2002:"
_NON_PRINTABLE = re.compile(
    "[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"
)
_FLOAT_RE = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


def _where(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    column = index - (text.rfind("\n", 0, index) + 1) + 1
    return f"line {line}, column {column}"


def _size(n: int) -> str:
    return f"{n / (1 << 20):g} MiB" if n >= 1 << 20 else f"{n} bytes"


def _read_text(path: str | os.PathLike[str], limit: int, kind: str) -> tuple[Path, str]:
    """The file's text: size-capped, decoded (BOM accepted), no control characters."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise FileFormatError(f"{p}: file not found") from None
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot read ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise FileFormatError(
            f"{p}: file larger than {_size(limit)}, the most wirecal reads as a {kind} file "
            "(is this the right file?)"
        )
    encoding = "utf-8-sig"
    if data.startswith((codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE)):
        encoding = "utf-32"
    elif data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        encoding = "utf-16"
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        good = data[: exc.start].decode(encoding, errors="replace")
        bad = data[exc.start : exc.start + 1].hex()
        raise FileFormatError(
            f"{p}: {_where(good, len(good))}: not {encoding.upper().removesuffix('-SIG')} "
            f"text (byte 0x{bad}); save the file as UTF-8"
        ) from None
    if kind == "YAML":
        bad_char = _NON_PRINTABLE.search(text)
        if bad_char is not None:
            char = bad_char.group()
            what = "a NUL byte" if char == "\0" else f"control character U+{ord(char):04X}"
            raise FileFormatError(
                f"{p}: {_where(text, bad_char.start())}: {what} is not allowed in a {kind} file"
            )
    return p, text


# -- YAML ---------------------------------------------------------------------------------
class _Refused(yaml.MarkedYAMLError):
    """A limit of this module, reported like a parser error at a position."""

    def __init__(self, problem: str, mark: Any) -> None:
        super().__init__(problem=problem, problem_mark=mark)


class _Loader(yaml.SafeLoader):
    """SafeLoader with a node budget, depth limit, duplicate-key check and core tags only."""

    yaml_constructors: ClassVar[dict[Any, Any]] = {
        tag: fn
        for tag, fn in yaml.SafeLoader.yaml_constructors.items()
        if tag is None  # construct_undefined: any other tag is an error
        or tag in {f"{_T}{t}" for t in ("null", "bool", "int", "float", "str", "seq", "map")}
    }
    # a class attribute in PyYAML, declared as an instance variable in its stubs
    yaml_implicit_resolvers: ClassVar[dict[Any, Any]] = {  # type: ignore[misc]
        first: [
            (tag, rx)
            for tag, rx in rules
            if tag not in (f"{_T}timestamp", f"{_T}value", f"{_T}float")
        ]
        for first, rules in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._expanded = 0
        self._open: set[str] = set()
        self._sizes: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded nodes, height)

    # composition: bounded depth and expanded size, no recursive aliases
    def _charge(self, nodes: int, depth: int, mark: Any) -> None:
        self._expanded += nodes
        if self._expanded > MAX_NODES:
            raise _Refused(
                f"the document expands to more than {MAX_NODES} values (aliases '*' "
                "repeat what they refer to); refused",
                mark,
            )
        if depth > MAX_DEPTH:
            raise _Refused(f"nesting deeper than {MAX_DEPTH} levels; refused", mark)

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise _Refused(
                    f"alias *{event.anchor} refers to a list or mapping that contains it",
                    event.start_mark,
                )
            target = self.anchors.get(event.anchor)
            if target is not None:
                size, height = self._sizes[id(target)]
                self._charge(size, self._depth + height, event.start_mark)
            return super().compose_node(parent, index)
        self._charge(0, self._depth + 1, event.start_mark)
        anchor = getattr(event, "anchor", None)
        self._depth += 1
        if anchor is not None:
            self._open.add(anchor)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open.discard(anchor)
        if isinstance(node, SequenceNode):
            children = node.value
        elif isinstance(node, MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        sizes = [self._sizes[id(c)] for c in children]
        self._sizes[id(node)] = (
            1 + sum(s for s, _ in sizes),
            1 + max((h for _, h in sizes), default=0),
        )
        self._charge(1, self._depth + 1, event.start_mark)
        return node

    # construction: duplicate keys, number limits
    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, value_node in node.value:
                if key_node.tag == f"{_T}merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:
                    continue  # unhashable: the base class says so
                if first is not None:
                    mark, earlier = first
                    values = ""
                    if isinstance(value_node, ScalarNode) and isinstance(earlier, ScalarNode):
                        values = f"{value_node.value} here, {earlier.value} "
                    raise _Refused(
                        f"duplicate key {key!r} ({values}first at line {mark.line + 1}, "
                        f"column {mark.column + 1}); each key may appear once in a mapping",
                        key_node.start_mark,
                    )
                seen[key] = (key_node.start_mark, value_node)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: ScalarNode) -> int:
        text = str(node.value).replace("_", "")
        digits = text.lstrip("+-")
        if len(digits) > MAX_INT_DIGITS:
            raise _Refused(
                f"integer of {len(digits)} digits; at most {MAX_INT_DIGITS} are read",
                node.start_mark,
            )
        if len(digits) > 1 and digits[0] == "0" and digits[1] not in "box":
            raise _Refused(
                f"number {node.value} has a leading zero (YAML reads it as octal); "
                f"write {digits.lstrip('0') or '0'}",
                node.start_mark,
            )
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node: ScalarNode) -> float:
        text = str(node.value)
        if len(text.replace("_", "").lstrip("+-")) > 400:
            raise _Refused("number of more than 400 characters; refused", node.start_mark)
        value = super().construct_yaml_float(node)
        if value in (float("inf"), float("-inf")) and "inf" not in text.lower():
            raise _Refused(
                f"number {text} is too large for a float (write .inf if infinity is meant)",
                node.start_mark,
            )
        return value

    def construct_undefined(self, node: Node) -> Any:
        tag = str(node.tag).replace(_T, "!!")
        raise _Refused(
            f"tag {tag} is not read here (only plain numbers, text, lists and mappings)",
            node.start_mark,
        )

    def get_marked_data(self) -> tuple[Any, dict[tuple[Any, ...], tuple[int, int, int, int]]]:
        node = self.get_single_node()
        if node is None:
            return None, {}
        data = self.construct_document(node)
        root = node.start_mark
        marks = {(): (root.line + 1, root.column + 1, root.line + 1, root.column + 1)}
        _collect_marks(node, (), marks, set())
        return data, marks


_Loader.add_constructor(None, _Loader.construct_undefined)
_Loader.add_constructor(f"{_T}int", _Loader.construct_yaml_int)
_Loader.add_constructor(f"{_T}float", _Loader.construct_yaml_float)
_Loader.add_implicit_resolver(f"{_T}float", _FLOAT_RE, list("-+0123456789."))
for _first in "-+0123456789.":  # floats before ints, as in SafeLoader
    _rules = _Loader.yaml_implicit_resolvers[_first]
    _rules.insert(0, _rules.pop())


try:  # libyaml scans and parses in C when PyYAML was built with it; same limits either way
    from yaml._yaml import CParser as _CParser

    _HAS_CPARSER = True
except ImportError:  # pragma: no cover - depends on the PyYAML build
    _HAS_CPARSER = False


class _FastLoader(_Loader):
    """:class:`_Loader` with the events from libyaml's parser (about 10x faster)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._events = _CParser(stream)

    def check_event(self, *choices: Any) -> bool:
        return self._events.check_event(*choices)

    def peek_event(self) -> Any:
        return self._events.peek_event()

    def get_event(self) -> Any:
        return self._events.get_event()

    def dispose(self) -> None:
        self._events.dispose()
        super().dispose()


def _collect_marks(
    node: Node,
    path: tuple[Any, ...],
    marks: dict[tuple[Any, ...], tuple[int, int, int, int]],
    seen: set[int],
) -> None:
    """Record each value's position; a node reached again through an alias is not repeated
    (a lookup under it falls back to the alias's parent)."""
    if id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, SequenceNode):
        for k, item in enumerate(node.value):
            m = item.start_mark
            marks[(*path, k)] = (m.line + 1, m.column + 1, m.line + 1, m.column + 1)
            _collect_marks(item, (*path, k), marks, seen)
    elif isinstance(node, MappingNode):
        for key_node, value_node in node.value:
            if not isinstance(key_node, ScalarNode):
                continue
            km, vm = key_node.start_mark, value_node.start_mark
            sub = (*path, str(key_node.value))
            marks.setdefault(sub, (km.line + 1, km.column + 1, vm.line + 1, vm.column + 1))
            _collect_marks(value_node, sub, marks, seen)


def _yaml_message(p: Path, exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    where = f" line {mark.line + 1}, column {mark.column + 1}:" if mark is not None else ""
    parts = [getattr(exc, "context", None), getattr(exc, "problem", None)]
    problem = ", ".join(str(x) for x in parts if x) or str(exc)
    problem = " ".join(problem.split())
    if isinstance(exc, _Refused):
        return f"{p}:{where} {problem}"
    return f"{p}:{where} invalid YAML: {problem}"


def read_yaml_marked(
    path: str | os.PathLike[str], *, max_bytes: int | None = None
) -> tuple[Any, Marks]:
    """Parse a YAML file within the limits of this module.

    Returns the data (plain dicts, lists, str, int, float, bool, None; aliases share
    objects) and the position of every value (:data:`Marks`). Any problem is a one-line
    :class:`FileFormatError` naming file, line and column.
    """
    p, text = _read_text(path, MAX_YAML_BYTES if max_bytes is None else max_bytes, "YAML")
    loader = (_FastLoader if _HAS_CPARSER and FAST else _Loader)(text)
    try:
        return loader.get_marked_data()
    except yaml.YAMLError as exc:
        raise FileFormatError(_yaml_message(p, exc)) from None
    except (RecursionError, MemoryError, ValueError, OverflowError) as exc:
        raise FileFormatError(f"{p}: cannot read this YAML ({type(exc).__name__})") from None
    finally:
        loader.dispose()


# -- JSON ---------------------------------------------------------------------------------
_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|(NaN|-?Infinity|-?[0-9][0-9.eE+-]*)', re.S)


class _JsonRefused(ValueError):
    def __init__(self, problem: str, literal: str | None = None) -> None:
        super().__init__(problem)
        self.literal = literal


def _json_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _JsonRefused(
            f"integer of {len(text.lstrip('-'))} digits; at most {MAX_INT_DIGITS} are read", text
        )
    return int(text)


def _json_float(text: str) -> float:
    value = float(text)
    if value in (float("inf"), float("-inf")):
        raise _JsonRefused(f"number {text[:40]} is too large for a float", text)
    return value


def _json_constant(text: str) -> float:
    raise _JsonRefused(f"{text} is not a JSON number (missing values are written as null)", text)


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _JsonRefused(f"duplicate key {key!r} in one object")
        out[key] = value
    return out


def _json_depth(data: Any) -> int:
    depth, stack = 0, [(data, 1)]
    while stack:
        value, level = stack.pop()
        if isinstance(value, dict):
            value = list(value.values())
        elif not isinstance(value, list):
            continue
        depth = max(depth, level)
        if level > MAX_DEPTH:
            break
        stack.extend((v, level + 1) for v in value if isinstance(v, dict | list))
    return depth


def read_json(path: str | os.PathLike[str], *, max_bytes: int | None = None) -> Any:
    """Parse a JSON file within the limits of this module (one-line FileFormatError)."""
    p, text = _read_text(path, MAX_JSON_BYTES if max_bytes is None else max_bytes, "JSON")
    try:
        data = json.loads(
            text,
            parse_int=_json_int,
            parse_float=_json_float,
            parse_constant=_json_constant,
            object_pairs_hook=_json_object,
        )
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            f"{p}: line {exc.lineno}, column {exc.colno}: invalid JSON: {exc.msg}"
        ) from None
    except _JsonRefused as exc:
        where = ""
        if exc.literal is not None:
            for m in _JSON_TOKEN.finditer(text):
                if m.group(1) is not None and m.group(1) == exc.literal:
                    where = f" {_where(text, m.start(1))}:"
                    break
        raise FileFormatError(f"{p}:{where} {exc}") from None
    except RecursionError:
        raise FileFormatError(f"{p}: nesting deeper than {MAX_DEPTH} levels; refused") from None
    except (MemoryError, ValueError) as exc:
        raise FileFormatError(f"{p}: cannot read this JSON ({type(exc).__name__})") from None
    if _json_depth(data) > MAX_DEPTH:
        raise FileFormatError(f"{p}: nesting deeper than {MAX_DEPTH} levels; refused")
    return data
