"""Measurement CSV files (DESIGN.md section 5): read into a :class:`Dataset` (the writers are
in :mod:`wirecal.io._measurements_write`).

A file has one header row, then one row per reading::

    # length_unit: mm, angle_unit: deg
    q1,q2,q3,q4,x,y,z,point,split
    10.5,20,-30,0,1200.25,35.5,800.125,p1,calibration

* one column per robot axis, named as in the robot file (degrees or, for prismatic axes,
  millimetres by default);
* then ``x, y, z`` (measured points) and/or one column per wire of the rig (readings; an
  empty cell means "not measured");
* optional ``point`` (id; rows with the same id are repeated readings of one pose) and
  ``split`` (``calibration`` | ``validation`` | empty).

Leading ``#`` lines are comments; ``length_unit: mm`` / ``angle_unit: deg`` in them declare
the file's units (a loader argument that contradicts them is an error). Separators ``,`` or
``;`` are detected from the header; decimal commas (``decimal=","``) need ``;``. Row numbers
in error messages are line numbers of the file (the header is row 1 unless comments precede
it), as a spreadsheet shows them.
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Mapping, Sequence
from itertools import compress
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError, FileFormatError
from wirecal.io._common import angle_factor, length_factor, read_yaml
from wirecal.io._dataset import SPLITS, Dataset
from wirecal.kinematics import RobotModel

POINT_NAMES = ("x", "y", "z")
_UNIT_RE = re.compile(r"\b(length_unit|angle_unit)\s*[:=]\s*([A-Za-z]+)")


# -- column mappings (CLI --columns) ------------------------------------------------------
def parse_column_mapping(text: str, where: str = "--columns") -> dict[str, str]:
    """Parse ``"q1=shoulder_pan_joint,x=measurement_x"`` into ``{canonical: name in file}``."""
    mapping: dict[str, str] = {}
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        key, eq, value = (s.strip() for s in item.partition("="))
        if not eq or not key or not value:
            raise DataError(
                f"{where}: expected canonical=column pairs separated by ',', got {item!r}"
            )
        if key in mapping:
            raise DataError(f"{where}: {key!r} is mapped twice")
        mapping[key] = value
    _check_mapping_values(mapping, where)
    return mapping


def load_column_mapping(spec: str | os.PathLike[str]) -> dict[str, str]:
    """A column mapping from a YAML file (``q1: shoulder_pan_joint`` per line) or, if
    ``spec`` is not an existing ``.yaml``/``.yml`` file, from ``"q1=a,q2=b"`` text."""
    p = Path(spec)
    if p.suffix.lower() not in (".yaml", ".yml"):
        return parse_column_mapping(str(spec))
    data = read_yaml(p)
    if not isinstance(data, Mapping):
        raise FileFormatError(
            f"{p}: expected a mapping 'canonical: column name', got {type(data).__name__}"
        )
    mapping = {}
    for key, value in data.items():
        if not isinstance(value, str | int) or isinstance(value, bool):
            raise FileFormatError(f"{p}: field {key!r}: expected a column name, got {value!r}")
        mapping[str(key)] = str(value)
    _check_mapping_values(mapping, str(p))
    return mapping


def _check_mapping_values(mapping: Mapping[str, str], where: str) -> None:
    seen: dict[str, str] = {}
    for key, value in mapping.items():
        if value in seen:
            raise DataError(
                f"{where}: column {value!r} is mapped to both {seen[value]!r} and {key!r}"
            )
        seen[value] = key


# -- reading ------------------------------------------------------------------------------
class _Table:
    """The cells of a CSV file with the line number of each data row.

    Plain files (no quotes) keep their data lines and go through numpy's C parser; the
    column-wise Python path (``cells``) runs for quoted files, decimal commas, and to name
    the cell at fault when the fast path fails.
    """

    def __init__(
        self,
        file: str,
        header: list[str],
        header_row: int,
        rows: NDArray[np.int64],
        decimal: str,
        sep: str,
        lines: list[str] | None,
        records: list[list[str]] | None = None,
    ) -> None:
        self.file, self.header, self.header_row = file, header, header_row
        self.rows, self.decimal, self.sep, self.lines = rows, decimal, sep, lines
        self.index = {name: k for k, name in enumerate(header)}
        self._records = records
        self._columns: list[tuple[str, ...]] | None = None

    def cells(self, name: str) -> tuple[str, ...]:
        if self._columns is None:
            records = self._records
            if records is None:
                records = [line.split(self.sep) for line in self.lines or []]
            self._columns = list(zip(*records, strict=True))
        return self._columns[self.index[name]]

    def error(
        self, message: str, k: int | None = None, column: str | None = None
    ) -> FileFormatError:
        where = f"row {self.header_row} (header)" if k is None else f"row {self.rows[k]}"
        col = f", column {column!r}" if column is not None else ""
        return FileFormatError(f"{self.file}: {where}{col}: {message}")

    def _fast(self, names: Sequence[str], dtype: Any, fill: bool = False) -> NDArray | None:
        if self.lines is None or (self.decimal != "." and dtype is float):
            return None
        lines = self.lines
        if fill:  # empty cells -> nan, for the reading columns
            sep = self.sep
            text = "\n" + "\n".join(lines) + "\n"
            text = text.replace("\n" + sep, "\nnan" + sep).replace(sep + "\n", sep + "nan\n")
            pair = sep + sep
            text = text.replace(pair, sep + "nan" + sep).replace(pair, sep + "nan" + sep)
            lines = text[1:-1].split("\n")
        try:
            return np.loadtxt(
                lines,
                delimiter=self.sep,
                usecols=[self.index[n] for n in names],
                ndmin=2,
                comments=None,
                dtype=dtype,
                quotechar=None,
            )
        except ValueError:
            return None

    def strings(self, name: str) -> NDArray[np.str_]:
        fast = self._fast([name], str)
        if fast is not None:
            return np.char.strip(fast[:, 0])
        return np.asarray([c.strip() for c in self.cells(name)], dtype=str)

    def integers(self, name: str) -> NDArray[np.int64] | None:
        fast = self._fast([name], np.int64)
        if fast is not None:
            return fast[:, 0]
        cells = self.cells(name)
        try:
            return np.fromiter(map(int, cells), dtype=np.int64, count=len(cells))
        except ValueError:
            return None

    def block(
        self, names: Sequence[str], what: str | Sequence[str], allow_missing: bool = False
    ) -> NDArray[np.float64]:
        """Numeric columns, shape (n_rows, len(names)); empty cells are NaN where
        ``allow_missing``, else errors. ``what`` names the quantity (per column or for all)."""
        whats = [what] * len(names) if isinstance(what, str) else list(what)
        values = self._fast(names, float, fill=allow_missing)
        if values is not None and not np.any(np.isinf(values)):
            if allow_missing or not np.any(np.isnan(values)):
                return values
        return np.stack(
            [self.numbers(n, w, allow_missing) for n, w in zip(names, whats, strict=True)], axis=1
        )

    def numbers(self, name: str, what: str, allow_missing: bool) -> NDArray[np.float64]:
        """The column as floats; empty cells are NaN where ``allow_missing``, else errors."""
        cells = self.cells(name)
        if self.decimal == ",":
            for k, c in enumerate(cells):
                if "." in c:
                    raise self.error(
                        f"expected a number with a decimal comma ({what}), got {c.strip()!r}",
                        k,
                        name,
                    )
            cells = tuple(c.replace(",", ".") for c in cells)
        try:
            if allow_missing:
                cells = tuple(c or "nan" for c in cells)
            values = np.fromiter(map(float, cells), dtype=float, count=len(cells))
        except ValueError:
            values = np.empty(len(cells))
            for k, c in enumerate(cells):
                try:
                    values[k] = float(c) if c.strip() or not allow_missing else math.nan
                except ValueError:
                    shown = c.strip().replace(".", ",") if self.decimal == "," else c.strip()
                    got = repr(shown) if shown else "an empty cell"
                    raise self.error(f"expected a number ({what}), got {got}", k, name) from None
        bad = np.isinf(values) | (np.isnan(values) & (not allow_missing))
        if np.any(bad):
            k = int(np.argmax(bad))
            need = "a finite number" if allow_missing else "a number (NaN is not allowed)"
            raise self.error(f"expected {need} ({what}), got {cells[k].strip()!r}", k, name)
        return values


def _read_table(path: Path, sep: str | None, decimal: str) -> tuple[_Table, dict[str, tuple]]:
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise FileFormatError(f"{file}: file not found") from None
    except UnicodeDecodeError:
        raise FileFormatError(f"{file}: not a UTF-8 text file") from None
    except OSError as exc:
        raise FileFormatError(f"{file}: cannot read ({exc.strerror})") from None
    lines = text.splitlines()
    declared: dict[str, tuple[str, int]] = {}
    start = 0
    while start < len(lines) and (
        not lines[start].strip() or lines[start].lstrip().startswith("#")
    ):
        for key, value in _UNIT_RE.findall(lines[start]):
            declared[key] = (value, start + 1)
        start += 1
    if start == len(lines):
        raise FileFormatError(f"{file}: empty file; expected a header row with the axis columns")
    header_line = lines[start]
    if sep is None:
        counts = {s: header_line.count(s) for s in (";", ",", "\t")}
        sep = max(counts, key=counts.__getitem__) if any(counts.values()) else ","
        if decimal == "," and sep == ",":
            raise FileFormatError(
                f"{file}: row {start + 1} (header): decimal commas need ';' as the separator, "
                "but the header is separated by ','"
            )
    header = [h.strip() for h in next(csv.reader([header_line], delimiter=sep))]
    body = lines[start + 1 :]
    blank = sep + " \t"
    keep = [bool(t) and t[0] != "#" for t in (line.strip(blank) for line in body)]
    rows = np.flatnonzero(keep) + start + 2
    plain = list(compress(body, keep))
    records = None
    if '"' in text:
        # quoted cells may hold separators: let the csv module split, one line per record
        records = list(csv.reader(plain, delimiter=sep))
        lengths = np.fromiter(map(len, records), dtype=np.int64, count=len(records))
    else:
        lengths = np.fromiter((line.count(sep) + 1 for line in plain), np.int64, len(plain))
    table = _Table(
        file,
        header,
        start + 1,
        rows.astype(np.int64),
        decimal,
        sep,
        None if records is not None else plain,
        records,
    )
    for k, name in enumerate(header):
        if not name:
            raise table.error(f"column {k + 1} has no name")
        if header.index(name) != k:
            raise table.error(
                f"column {name!r} appears twice (columns {header.index(name) + 1} and {k + 1})"
            )
    if not plain:
        raise table.error("no data rows after the header")
    bad = np.flatnonzero(lengths != len(header))
    if bad.size:
        k = int(bad[0])
        raise table.error(
            f"expected {len(header)} cells as in the header (separator {sep!r}), got {lengths[k]}",
            k,
        )
    return table, declared


def _unit(
    arg: str | None, declared: dict[str, tuple[str, int]], key: str, default: str, file: str
) -> str:
    if key not in declared:
        if arg is None:
            # DESIGN.md §3: a file declares its units; a loader rejects one without them
            raise FileFormatError(
                f"{file}: {key} not declared: start the file with a comment line "
                f"'# length_unit: mm, angle_unit: deg' or give the unit (--{key.replace('_', '-')})"
            )
        return arg
    value, line = declared[key]
    if arg is not None and arg != value:
        raise FileFormatError(
            f"{file}: row {line}: the file declares {key} {value!r}, but {key}={arg!r} was given"
        )
    return value


def read_measurements(
    path: str | os.PathLike[str],
    robot: RobotModel | Sequence[str],
    wire_names: Sequence[str] | None = None,
    *,
    sep: str | None = None,
    decimal: str = ".",
    length_unit: str | None = None,
    angle_unit: str | None = None,
    columns: Mapping[str, str] | None = None,
    split_column: str = "split",
    point_column: str = "point",
    ignore_columns: Sequence[str] = (),
    require_measurements: bool = True,
) -> Dataset:
    """Read a measurement CSV file into a :class:`Dataset` (SI units).

    Parameters
    ----------
    path : path-like
        The CSV file (module docstring: format).
    robot : RobotModel or sequence of str
        Gives the axis column names (and which axes are prismatic); a plain list of names
        means revolute axes only.
    wire_names : sequence of str, optional
        The rig's wires; columns of these names are readings [length unit]. Without it only
        ``x, y, z`` measurements are read.
    sep : str, optional
        Cell separator; default: detected from the header (``,``, ``;`` or tab).
    decimal : {'.', ','}
        Decimal mark; ``','`` needs ``;`` (or tab) separators.
    length_unit, angle_unit : str, optional
        Units of the file (``mm``/``m``, ``deg``/``rad``). Default: as declared in the file's
        comment lines, else ``mm`` and ``deg``. Contradicting the file is an error.
    columns : mapping, optional
        ``{canonical name: name in the file}``, e.g. ``{"q1": "shoulder_pan_joint"}``.
    split_column, point_column : str
        Canonical names of the optional split and point-id columns.
    ignore_columns : sequence of str
        Columns of the file to skip (any other unknown column is an error).
    require_measurements : bool
        With ``False`` a file of axis values only (poses to run, targets) is accepted.

    Raises
    ------
    FileFormatError
        One line naming the file, the row (line number) and the column.
    """
    _check_sep(sep, decimal)
    p = Path(path)
    file = str(p)
    if isinstance(robot, RobotModel):
        axes, revolute = robot.axis_names, robot.revolute_axes
    elif isinstance(robot, str):
        raise DataError(f"robot: expected a RobotModel or a list of axis names, got {robot!r}")
    else:
        axes = tuple(str(a) for a in robot)
        revolute = np.ones(len(axes), dtype=bool)
    wires = tuple(wire_names) if wire_names is not None else ()
    canonical = (*axes, *POINT_NAMES, *wires, point_column, split_column)
    mapping = dict(columns or {})
    for key in mapping:
        if key not in canonical:
            raise DataError(
                f"columns: {key!r} is not a column wirecal reads; expected one of "
                f"{', '.join(canonical)}"
            )
    _check_mapping_values(mapping, "columns")
    table, declared = _read_table(p, sep, decimal)
    lf = length_factor(
        _unit(length_unit, declared, "length_unit", "mm", file), f"{file}: length_unit"
    )
    af = angle_factor(_unit(angle_unit, declared, "angle_unit", "deg", file), f"{file}: angle_unit")

    def name(c: str) -> str:
        return mapping.get(c, c)

    def label(c: str) -> str:
        return f"{name(c)!r} (for {c!r})" if name(c) != c else repr(c)

    for c, target in mapping.items():
        if target not in table.index and c not in axes:
            raise table.error(f"column {target!r} (mapped to {c!r}) is not in the file")
    for a in axes:
        if name(a) not in table.index:
            raise table.error(
                f"missing axis column {label(a)}; robot axes: {', '.join(axes)}; "
                f"file columns: {', '.join(table.header)}"
            )
    used = {name(c) for c in canonical if name(c) in table.index} | set(ignore_columns)
    for col in table.header:
        if col not in used:
            hint = f"a wire of the rig ({', '.join(wires)})" if wires else "a wire (no rig given)"
            raise table.error(
                f"column {col!r} is not an axis ({', '.join(axes)}), x/y/z, "
                f"{point_column}, {split_column} or {hint}"
            )

    present = [c for c in POINT_NAMES if name(c) in table.index]
    if present and len(present) != 3:
        missing = [c for c in POINT_NAMES if c not in present]
        raise table.error(f"points need all of x, y, z; missing {', '.join(missing)}")
    # one pass over the file for the axes and the points
    values = table.block(
        [name(c) for c in (*axes, *present)],
        ["axis value"] * len(axes) + ["point coordinate"] * len(present),
    )
    q = values[:, : len(axes)] * np.where(revolute, af, lf)
    points = values[:, len(axes) :] * lf if present else None
    readings = None
    present = [k for k, w in enumerate(wires) if name(w) in table.index]
    if present:
        readings = np.full((len(table.rows), len(wires)), np.nan)
        readings[:, present] = lf * table.block(
            [name(wires[k]) for k in present], "wire reading", allow_missing=True
        )
    if points is None and readings is None and require_measurements:
        expected = f"x, y, z or wire columns ({', '.join(wires)})" if wires else "x, y, z"
        raise table.error(f"no measurement columns; expected {expected}")

    point_ids = None
    if name(point_column) in table.index:
        point_ids = table.integers(name(point_column))
        if point_ids is None:
            point_ids = table.strings(name(point_column))
            empty = point_ids == ""
            if np.any(empty):
                k = int(np.argmax(empty))
                raise table.error("empty point id", k, name(point_column))
    split = None
    if name(split_column) in table.index:
        raw = table.strings(name(split_column))
        split = np.char.lower(raw)
        bad = ~np.isin(split, SPLITS)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise table.error(
                f"expected 'calibration', 'validation' or empty, got {str(raw[k])!r}",
                k,
                name(split_column),
            )
    return Dataset(
        q=q,
        points=points,
        readings=readings,
        wire_names=wires if readings is not None else (),
        point_ids=point_ids,
        split=split,
        rows=table.rows,
        file=file,
        axis_names=axes,
    )


def _check_sep(sep: str | None, decimal: str) -> None:
    if decimal not in (".", ","):
        raise DataError(f"decimal: expected '.' or ',', got {decimal!r}")
    if sep is None:
        return
    if len(sep) != 1 or sep in '"#\r\n .0123456789' or (sep == "," and decimal == ","):
        raise DataError(
            f"sep: expected one character such as ',' or ';' (';' with decimal commas), got {sep!r}"
        )
