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
# one unit rule for every CSV a command reads: the file's declaration (a leading comment
# line '# length_unit: mm, angle_unit: deg'), else the flag, else the command refuses and
# asks for the units of the columns the file has
ANGLE_HELP = (
    "angle unit of the CSV's angle columns, deg or rad; used only when the file declares no "
    "angle_unit (a '# angle_unit: deg' line): then a file with angle columns needs this flag"
)
LENGTH_HELP = (
    "length unit of the CSV's length columns, mm or m; used only when the file declares no "
    "length_unit (a '# length_unit: mm' line): then a file with length columns needs this flag"
)
COLUMNS_HELP = (
    "where the file's columns are: 'q1=joint_1,x=x_t-x_dif,…' (a column name, or an expression "
    "of columns and numbers with + - * / % and parentheses; 'validation=EXPR' marks the rows "
    "where EXPR is not 0 as validation rows), or a YAML file of that mapping"
)
LIMITS_HELP = "accept axis values outside the robot's axis limits (deliberate use)"


def column_mapping(spec: str | None) -> dict[str, str] | None:
    """``--columns``: inline ``a=b,…`` or a YAML file."""
    from wirecal.io import load_column_mapping, parse_column_mapping

    if not spec:
        return None
    if Path(spec).suffix in (".yaml", ".yml") or Path(spec).is_file():
        return load_column_mapping(spec)
    return parse_column_mapping(spec)


def print_ignored(read) -> None:
    """One summary line listing the columns of a file the reader did not use."""
    cols = getattr(read, "ignored_columns", ())
    if cols:
        shown = ", ".join(cols[:12]) + (f" and {len(cols) - 12} more" if len(cols) > 12 else "")
        console.print(f"{read.file}: ignored columns (not read): {shown}")


def check_decimal(decimal: str) -> str:
    if decimal not in (".", ","):
        raise DataError(f"--decimal: expected '.' or ',', got {decimal!r}")
    return decimal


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
    "err_console",
    "fmt",
    "out_path",
    "print_ignored",
    "table",
    "typer",
]
