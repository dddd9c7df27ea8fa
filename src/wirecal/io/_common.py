"""Shared helpers of the file edge: YAML reading with precise errors and unit factors
(atomic writes are in :mod:`wirecal.io._atomic`).

Units: files declare ``length_unit`` (``mm`` or ``m``) and ``angle_unit`` (``deg`` or
``rad``); :func:`length_factor` and :func:`angle_factor` give the factor to SI.
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from wirecal._errors import FileFormatError

# io/_rig.py and io/_result.py import it from here with the other helpers
from wirecal.io._atomic import atomic_write_text as atomic_write_text
from wirecal.io._parse import Marks, read_yaml_marked

LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}


def to_si(value: float, unit: str) -> float:
    """A file value in ``unit`` (mm, m, deg, rad) as SI, rounded once.

    Millimetres are divided by 1000 (so ``9`` mm is exactly the float ``0.009`` m), degrees
    multiplied by π/180.
    """
    if unit == "mm":
        return value / 1000.0
    if unit == "deg":
        return value * (math.pi / 180.0)
    if unit in ("m", "rad", "1"):
        return float(value)
    raise FileFormatError(f"unknown unit {unit!r}")


def from_si(value: float, unit: str) -> float:
    """An SI value in ``unit`` for writing, chosen so that :func:`to_si` gives it back.

    The nearest float to the exact conversion is tried first, then its neighbours; this is
    exact for every value that came from a file in that unit. For the rare SI value no float
    in ``unit`` maps back to (about 2 % of arbitrary doubles in mm), the nearest is written
    and the round trip is within one unit in the last place.
    """
    if unit not in ("mm", "deg", "m", "rad", "1"):
        raise FileFormatError(f"unknown unit {unit!r}")
    if unit in ("m", "rad", "1") or not math.isfinite(value):
        return float(value)
    guess = value * 1000.0 if unit == "mm" else value * (180.0 / math.pi)
    candidate = guess
    for _ in range(4):
        if to_si(candidate, unit) == value:
            return candidate
        candidate = math.nextafter(candidate, math.inf)
    candidate = guess
    for _ in range(4):
        candidate = math.nextafter(candidate, -math.inf)
        if to_si(candidate, unit) == value:
            return candidate
    return guess


def length_factor(unit: str, where: str = "length_unit") -> float:
    """Metres per ``unit`` (``mm`` or ``m``)."""
    try:
        return LENGTH_UNITS[unit]
    except (KeyError, TypeError):
        raise FileFormatError(f"{where}: expected 'mm' or 'm', got {unit!r}") from None


def angle_factor(unit: str, where: str = "angle_unit") -> float:
    """Radians per ``unit`` (``deg`` or ``rad``)."""
    try:
        return ANGLE_UNITS[unit]
    except (KeyError, TypeError):
        raise FileFormatError(f"{where}: expected 'deg' or 'rad', got {unit!r}") from None


#: How a robot or rig file keeps values that look like another unit (they are refused).
UNIT_OVERRIDE = "if they are meant, add 'check_units: false' to the file"


def length_unit_problem(
    largest: float, unit: str, metres_below: float, millimetres_above: float, what: str, of: str
) -> str | None:
    """Why the ``largest`` length of a file (in its declared ``unit``) looks like the other
    unit: metres under ``mm`` (``0 < largest < metres_below``), millimetres under ``m``
    (``largest > millimetres_above``); else None. ``what`` names the values, ``of`` which
    ones are compared (``"link lengths"``, ``"|a|, |d|"``)."""
    if unit == "mm" and 0.0 < largest < metres_below:
        other = "metres"
    elif unit == "m" and largest > millimetres_above:
        other = "millimetres"
    else:
        return None
    return (
        f"the {what} look like {other} (largest {of} is {largest:g}), but the file declares "
        f"length_unit: {unit}; {UNIT_OVERRIDE}"
    )


_UNIT_SYNONYMS = {
    "millimeter": "mm",
    "millimeters": "mm",
    "millimetre": "mm",
    "millimetres": "mm",
    "meter": "m",
    "meters": "m",
    "metre": "m",
    "metres": "m",
    "degree": "deg",
    "degrees": "deg",
    "radian": "rad",
    "radians": "rad",
}


def declared_unit(fields: Fields, key: str, options: tuple[str, ...]) -> str:
    """The unit a file declares in ``key`` (required), one of ``options``, with a hint for a
    near miss (``MM``, ``millimetres``, ``inch``)."""
    value = fields.require(key, " or ".join(repr(o) for o in options))
    if isinstance(value, str) and value in options:
        return value
    hint = ""
    if isinstance(value, str):
        guess = _UNIT_SYNONYMS.get(value.strip().lower(), value.strip().lower())
        if guess in options:
            hint = f" (write {guess!r})"
        else:
            hint = f"; wirecal reads no other unit here: convert the file's values to {options[0]}"
    raise fields.error(
        key, f"expected {' or '.join(repr(o) for o in options)}, got {value!r}{hint}"
    )


class _FlowListDumper(yaml.SafeDumper):
    """Short lists of scalars (vectors, limits) on one line, everything else in blocks."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(v, int | float | str) for v in data) and len(data) <= 8
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_FlowListDumper.add_representer(list, _represent_list)


def dump_yaml(data: Any) -> str:
    """YAML text of a file mapping, keys in their order, vectors as flow lists."""
    return yaml.dump(data, Dumper=_FlowListDumper, sort_keys=False, allow_unicode=True, width=100)


def builtin_names(kind: str) -> list[str]:
    """Names of the ``<kind>-*.yaml`` files shipped in ``wirecal/library`` (robot, rig)."""
    lib = resources.files("wirecal.library")
    prefix = f"{kind}-"
    return sorted(
        p.name[len(prefix) : -len(".yaml")]
        for p in lib.iterdir()
        if p.name.startswith(prefix) and p.name.endswith(".yaml")
    )


def resolve_builtin(spec: str | os.PathLike[str], kind: str) -> Path:
    """A file path, or the path of the built-in ``kind`` (robot, rig) named ``spec``."""
    p = Path(spec)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    names = builtin_names(kind)
    if str(spec) in names:
        return Path(str(resources.files("wirecal.library") / f"{kind}-{spec}.yaml"))
    raise FileFormatError(
        f"{spec}: no such {kind} file and no built-in {kind} of that name "
        f"(built-in: {', '.join(names)})"
    )


def read_yaml(path: str | os.PathLike[str]) -> Any:
    """Parse a YAML file within the limits of :mod:`wirecal.io._parse` (size, depth, alias
    expansion, duplicate keys, number range); any problem is a one-line FileFormatError
    naming file, line and column."""
    return read_yaml_marked(path)[0]


def _suggest(key: Any, allowed: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Fields:
    """Typed access to one mapping of a file, with errors that name the file, the position
    (line, column, when the file was parsed with :func:`read_yaml_marked`) and the field path.

    >>> f = Fields({"a": 1}, "robot.yaml")  # doctest: +SKIP
    >>> f.number("a")                      # doctest: +SKIP
    """

    def __init__(
        self,
        data: Any,
        file: str,
        at: tuple[str | int, ...] = (),
        marks: Marks | None = None,
    ) -> None:
        self.file = str(file)
        self.at = tuple(at)
        self.marks: Marks = marks or {}
        self.path = _dotted(self.at)
        if not isinstance(data, Mapping):
            what = (
                "the file is empty"
                if data is None and not self.at
                else (f"got {type(data).__name__}")
            )
            raise FileFormatError(
                f"{self.file}:{self._where(())} {self.path or 'top level'}: expected a mapping, "
                f"{what}"
            )
        self.data = data

    def _where(self, sub: tuple[str | int, ...], *, key: bool = False) -> str:
        """`` line L, column C:`` of ``self.at + sub`` (or its nearest marked parent)."""
        path = (*self.at, *sub)
        while True:
            mark = self.marks.get(tuple(k if isinstance(k, int) else str(k) for k in path))
            if mark is not None:
                line, col = (mark[0], mark[1]) if key else (mark[2], mark[3])
                return f" line {line}, column {col}:"
            if not path:
                return ""
            path = path[:-1]

    def _name(self, key: str | int | tuple[str | int, ...]) -> str:
        sub = key if isinstance(key, tuple) else ((key,) if key != "" else ())
        return _dotted((*self.at, *sub))

    def error(
        self, key: str | int | tuple[str | int, ...], message: str, *, at_key: bool = False
    ) -> FileFormatError:
        """A FileFormatError at field ``key`` (a key, or a path below this mapping)."""
        sub = key if isinstance(key, tuple) else ((key,) if key != "" else ())
        return FileFormatError(
            f"{self.file}:{self._where(sub, key=at_key)} field '{self._name(key)}': {message}"
        )

    def has(self, key: str) -> bool:
        return key in self.data and self.data[key] is not None

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def require(self, key: str, expected: str) -> Any:
        if not self.has(key):
            raise self.error(key, f"missing; expected {expected}")
        return self.data[key]

    def string(self, key: str, default: str | None = None) -> str:
        if not self.has(key):
            if default is not None:
                return default
            raise self.error(key, "missing; expected a string")
        value = self.data[key]
        if not isinstance(value, str | int | float) or isinstance(value, bool):
            raise self.error(key, f"expected a string, got {value!r}")
        return str(value)

    def flag(self, key: str, default: bool) -> bool:
        if not self.has(key):
            return default
        value = self.data[key]
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {value!r}")
        return value

    def choice(self, key: str, options: tuple[str, ...], default: str | None = None) -> str:
        value = self.string(key, default)
        if value not in options:
            raise self.error(
                key,
                f"expected one of {', '.join(options)}, got {value!r}{_suggest(value, options)}",
            )
        return value

    def number(self, key: str, default: float | None = None) -> float:
        if not self.has(key):
            if default is not None:
                return float(default)
            raise self.error(key, "missing; expected a number")
        return self._to_number(self.data[key], (key,))

    def _to_number(self, value: Any, sub: tuple[str | int, ...], allow_inf: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(sub, f"expected a number, got {value!r}")
        try:
            number = float(value)
        except OverflowError:
            raise self.error(sub, "number too large") from None
        if allow_inf and math.isinf(number):
            return number
        if not math.isfinite(number):
            raise self.error(sub, f"expected a finite number, got {value!r}")
        return number

    def vector(
        self,
        key: str,
        length: int,
        default: list[float] | None = None,
        *,
        allow_inf: bool = False,
    ) -> list[float]:
        if not self.has(key):
            if default is not None:
                return list(default)
            raise self.error(key, f"missing; expected a list of {length} numbers")
        value = self.data[key]
        if not isinstance(value, list | tuple):
            raise self.error(key, f"expected a list of {length} numbers, got {value!r}")
        if len(value) != length:
            raise self.error(key, f"expected {length} numbers, got {len(value)}: {value!r}")
        return [self._to_number(v, (key, k), allow_inf) for k, v in enumerate(value)]

    def items(self, key: str, required: bool = True) -> list[Fields]:
        if not self.has(key):
            if required:
                raise self.error(key, "missing; expected a list of mappings")
            return []
        value = self.data[key]
        if not isinstance(value, list):
            raise self.error(key, f"expected a list, got {type(value).__name__}")
        return [Fields(v, self.file, (*self.at, key, k), self.marks) for k, v in enumerate(value)]

    def sub(self, key: str) -> Fields:
        return Fields(self.require(key, "a mapping"), self.file, (*self.at, key), self.marks)

    def unknown(self, allowed: tuple[str, ...]) -> list[str]:
        return [k for k in self.data if k not in allowed]

    def check_keys(self, allowed: tuple[str, ...], what: str = "field") -> None:
        """Refuse the first key not in ``allowed``, suggesting the closest allowed one."""
        for key in self.data:
            if key not in allowed:
                raise self.error(
                    key,
                    f"unknown {what} {key!r}{_suggest(key, allowed)}; "
                    f"expected one of {', '.join(allowed)}",
                    at_key=True,
                )


def _dotted(path: tuple[str | int, ...]) -> str:
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out
