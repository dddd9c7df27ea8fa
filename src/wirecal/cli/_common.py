"""Helpers shared by the commands: loading robots/rigs/datasets with the file-dialect
options, and rich tables. Nothing here computes; it only connects the CLI to the API."""

from __future__ import annotations

import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from wirecal._errors import DataError

# piped output (logs, CI, tests) gets a width that fits the tables instead of 80 columns
_WIDTH = None if sys.stdout.isatty() else 132
console = Console(highlight=False, markup=False, width=_WIDTH)

err_console = Console(stderr=True, highlight=False, markup=False)

SEP_HELP = "cell separator of the CSV (default: detected, ',' or ';')"
DECIMAL_HELP = "decimal mark of the CSV: '.' or ',' (decimal commas need ';' separators)"
ANGLE_HELP = "angle unit of the axis columns: deg or rad (default: as the file declares, else deg)"
LENGTH_HELP = "length unit of the CSV: mm or m (default: as the file declares, else mm)"
COLUMNS_HELP = (
    "column names in the file: 'q1=shoulder_pan,x=meas_x,…' or a YAML file of such a mapping"
)


def column_mapping(spec: str | None) -> dict[str, str] | None:
    """``--columns``: inline ``a=b,…`` or a YAML file."""
    from wirecal.io import load_column_mapping, parse_column_mapping

    if not spec:
        return None
    if Path(spec).suffix in (".yaml", ".yml") or Path(spec).is_file():
        return load_column_mapping(spec)
    return parse_column_mapping(spec)


def check_decimal(decimal: str) -> str:
    if decimal not in (".", ","):
        raise DataError(f"--decimal: expected '.' or ',', got {decimal!r}")
    return decimal


def dataset_of(data, robot):
    """The io Dataset of simulated rows (``wirecal.simulation.SimulatedData``), for the
    standard CSV writer."""
    from wirecal.io import Dataset

    return Dataset(
        q=data.q,
        points=data.points,
        readings=data.readings,
        wire_names=data.wire_names,
        point_ids=data.point_ids,
        split=data.split,
        axis_names=robot.axis_names,
    )


def table(title: str, columns: list[str], rows: list[list[str]], right: int = 1) -> Table:
    """A rich table; columns from index ``right`` on are right-aligned (numbers)."""
    # the consoles print without markup: units like "[mm]" and text from data stay as is
    t = Table(title=title, title_justify="left", header_style="bold")
    for k, c in enumerate(columns):
        t.add_column(c, justify="right" if k >= right else "left")
    for r in rows:
        t.add_row(*(str(c) for c in r))
    return t


def fmt(value: float | None, digits: int = 4) -> str:
    if value is None:
        return "—"
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if v != v:  # NaN
        return "—"
    return f"{v:.{digits}f}"


def out_path(path: Path | None, option: str) -> Path | None:
    """Check an output path's folder exists before any work is done."""
    if path is not None and not path.parent.exists():
        raise DataError(f"{option} {path}: folder {path.parent} does not exist")
    return path


__all__ = [
    "check_decimal",
    "column_mapping",
    "console",
    "dataset_of",
    "err_console",
    "fmt",
    "out_path",
    "table",
    "typer",
]
