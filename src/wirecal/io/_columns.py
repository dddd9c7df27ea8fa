"""Column mappings for measurement CSV files (``--columns``): which column of a file, or which
simple expression of its columns, gives each quantity wirecal reads.

A mapping is ``{canonical name: source}``; a source is the name of a column of the file, or
an expression of column names and numbers with ``+ - * / %``, parentheses and unary minus::

    q1=joint_1, x=x_t - x_dif, z=(z_t - z_dif) / 1000, validation=step_order % 2

Names are letters, digits, ``_`` and ``.`` (not starting with a digit); a name with other
characters is written in backticks or double quotes (`` `x (mm)` ``). A source that is exactly
the name of a column of the file is that column, whatever characters it holds. Expressions
are parsed by a small recursive-descent parser (no ``eval``) and evaluated with numpy on the
numeric columns; the usual precedence holds (``*``, ``/``, ``%`` before ``+``, ``-``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError, FileFormatError
from wirecal.io._common import read_yaml

_TOKEN = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_.]*)"
    r"|`(?P<bq>[^`]*)`"
    r'|"(?P<dq>[^"]*)"'
    r"|(?P<op>[-+*/%()]))"
)
_MAX_LENGTH = 1000
_MAX_DEPTH = 50


@dataclass(frozen=True)
class Expression:
    """A parsed column expression: a tree of ``("num", value)``, ``("col", name)``,
    ``("neg", node)`` and ``(op, left, right)`` nodes."""

    text: str
    tree: tuple
    columns: tuple[str, ...]

    @property
    def is_column(self) -> bool:
        """True when the expression is one column name alone."""
        return self.tree[0] == "col"

    def evaluate(self, column: Callable[[str], NDArray[np.float64]]) -> NDArray[np.float64]:
        """The values, with ``column(name)`` giving each column as floats (n_rows,)."""
        with np.errstate(all="ignore"):
            return np.asarray(_eval(self.tree, column), dtype=float)


def _eval(node: tuple, column: Callable[[str], NDArray[np.float64]]):
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "col":
        return column(node[1])
    if kind == "neg":
        return -_eval(node[1], column)
    a, b = _eval(node[1], column), _eval(node[2], column)
    if kind == "+":
        return a + b
    if kind == "-":
        return a - b
    if kind == "*":
        return a * b
    if kind == "/":
        return np.divide(a, b)  # x / 0 gives inf or nan: the reader names the row
    return np.mod(a, b)  # as Python's %: the sign of the divisor; x % 0 gives nan


class _Parser:
    def __init__(self, text: str, where: str) -> None:
        self.where, self.text = where, text
        self.tokens: list[tuple[str, str]] = []
        pos = 0
        while pos < len(text):
            if text[pos:].strip() == "":
                break
            m = _TOKEN.match(text, pos)
            if m is None or m.end() == pos:
                raise self.error(f"unexpected {text[pos:].strip()[:1]!r} at character {pos + 1}")
            kind = m.lastgroup or ""
            value = m.group(kind)
            self.tokens.append(("name" if kind in ("bq", "dq") else kind, value))
            pos = m.end()
        self.k = 0
        self.depth = 0
        self.columns: list[str] = []

    def error(self, message: str) -> DataError:
        return DataError(f"{self.where}: {message} in expression {self.text!r}")

    def peek(self) -> tuple[str, str] | None:
        return self.tokens[self.k] if self.k < len(self.tokens) else None

    def take(self) -> tuple[str, str]:
        tok = self.peek()
        if tok is None:
            raise self.error("unexpected end")
        self.k += 1
        return tok

    def parse(self) -> tuple:
        if not self.tokens:
            raise self.error("empty source")
        tree = self.sum()
        if self.peek() is not None:
            raise self.error(f"unexpected {self.peek()[1]!r}")  # type: ignore[index]
        return tree

    def sum(self) -> tuple:
        node = self.product()
        while (tok := self.peek()) is not None and tok[0] == "op" and tok[1] in "+-":
            self.k += 1
            node = (tok[1], node, self.product())
        return node

    def product(self) -> tuple:
        node = self.unary()
        while (tok := self.peek()) is not None and tok[0] == "op" and tok[1] in "*/%":
            self.k += 1
            node = (tok[1], node, self.unary())
        return node

    def unary(self) -> tuple:
        tok = self.peek()
        if tok is not None and tok[0] == "op" and tok[1] in "+-":
            self.k += 1
            self._enter()
            inner = self.unary()
            self.depth -= 1
            return ("neg", inner) if tok[1] == "-" else inner
        return self.atom()

    def _enter(self) -> None:
        self.depth += 1
        if self.depth > _MAX_DEPTH:
            raise self.error(f"nested deeper than {_MAX_DEPTH} levels")

    def atom(self) -> tuple:
        kind, value = self.take()
        if kind == "num":
            return ("num", float(value))
        if kind == "name":
            if not value:
                raise self.error("empty column name")
            self.columns.append(value)
            return ("col", value)
        if value == "(":
            self._enter()
            node = self.sum()
            self.depth -= 1
            if self.take() != ("op", ")"):
                raise self.error("expected ')'")
            return node
        raise self.error(f"unexpected {value!r}")


def parse_expression(text: str, where: str = "columns") -> Expression:
    """Parse a column expression (module docstring); DataError naming ``where`` if it is
    not one."""
    if len(text) > _MAX_LENGTH:
        raise DataError(f"{where}: expression longer than {_MAX_LENGTH} characters")
    p = _Parser(text, where)
    tree = p.parse()
    return Expression(text.strip(), tree, tuple(dict.fromkeys(p.columns)))


def source_expression(source: str, header: Mapping[str, int] | set[str], where: str) -> Expression:
    """The expression of one mapping source: a column of the file by its exact name, else
    the parsed expression."""
    if source in header:
        return Expression(source, ("col", source), (source,))
    return parse_expression(source, where)


# -- mappings ----------------------------------------------------------------------------
def _split_items(text: str) -> list[str]:
    """Split ``a=b, c=(d-e)`` at the commas outside quotes."""
    items: list[str] = []
    cur: list[str] = []
    quote = ""
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in '`"':
            quote = ch
        elif ch == ",":
            items.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    items.append("".join(cur))
    return [s.strip() for s in items if s.strip()]


def parse_column_mapping(text: str, where: str = "columns") -> dict[str, str]:
    """Parse ``"q1=shoulder_pan_joint,x=x_t-x_dif"`` into ``{canonical: source}``; every
    source that is not a plain column name is checked to be a valid expression."""
    mapping: dict[str, str] = {}
    for item in _split_items(text):
        key, eq, value = (s.strip() for s in item.partition("="))
        if not eq or not key or not value:
            raise DataError(
                f"{where}: expected canonical=column pairs separated by ',', got {item!r}"
            )
        if key in mapping:
            raise DataError(f"{where}: {key!r} is mapped twice")
        parse_expression(value, f"{where}: {key}")
        mapping[key] = value
    _check_mapping_values(mapping, where)
    return mapping


def load_column_mapping(spec: str | os.PathLike[str], where: str = "columns") -> dict[str, str]:
    """A column mapping from a YAML file (``q1: shoulder_pan_joint``, ``x: x_t - x_dif`` per
    line) or, if ``spec`` is not a ``.yaml``/``.yml`` file, from ``"q1=a,q2=b"`` text."""
    p = Path(spec)
    if p.suffix.lower() not in (".yaml", ".yml"):
        return parse_column_mapping(str(spec), where)
    data = read_yaml(p)
    if not isinstance(data, Mapping):
        raise FileFormatError(
            f"{p}: expected a mapping 'canonical: column name', got {type(data).__name__}"
        )
    mapping = {}
    for key, value in data.items():
        if not isinstance(value, str | int) or isinstance(value, bool):
            raise FileFormatError(
                f"{p}: field {key!r}: expected a column name or expression, got {value!r}"
            )
        try:
            parse_expression(str(value), f"{p}: field {key!r}")
        except DataError as exc:
            raise FileFormatError(str(exc)) from None
        mapping[str(key)] = str(value)
    _check_mapping_values(mapping, str(p))
    return mapping


def _check_mapping_values(mapping: Mapping[str, str], where: str) -> None:
    seen: dict[str, str] = {}
    for key, value in mapping.items():
        if value in seen and key != "validation" and seen[value] != "validation":
            raise DataError(
                f"{where}: column {value!r} is mapped to both {seen[value]!r} and {key!r}"
            )
        seen[value] = key
