"""``wirecal robots``: the built-in robot listing, without typer (issue 17.1).

The rows come from the files as written: :func:`read_summary` reads the four fields of a
file written in the plain form the built-ins use (a line-by-line reader, ~0.1 s of CPU less
than importing yaml and the library); any other form goes to the YAML reader
(:func:`wirecal.library.robot_summary`), and a model is built only for a file that states
its axes implicitly. rich prints the table (the same call for the light path and the typer
command).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

#: Title, columns and console width of the listing.
TITLE = "built-in robots"
HEADERS = ("name", "convention", "axes", "source")
WIDTH = 120


def robot_rows() -> list[tuple[str, str, str, str]]:
    """One row per built-in robot: name, convention, axes (count and names), source."""
    rows = []
    for name, path in _builtin_robot_files().items():
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            text = ""  # the library's reader says what is wrong with it
        row = read_summary(text, name)
        if row is None:
            from wirecal.library import robot_summary

            summary = robot_summary(name)
            if summary is None:  # the axes are implicit: build the model
                from wirecal.io import load_robot

                m = load_robot(name)
                row = (m.name, m.convention, m.axis_names, m.source)
            else:
                row = (summary.name, summary.convention, summary.axis_names, summary.source)
        axes = f"{len(row[2])} ({', '.join(row[2])})"
        rows.append((name, row[1], axes, row[3]))
    return rows


def _builtin_robot_files() -> dict[str, Traversable]:
    """Name -> file of the built-in robots (as :func:`wirecal.library.builtin_files`)."""
    folder = Path(__file__).parents[1] / "library"
    if not folder.is_dir():  # not a plain folder (a zip …): ask the library
        from importlib import resources

        from wirecal.library import builtin_files

        files = resources.files("wirecal.library")
        return {n: files.joinpath(f) for n, f in builtin_files("robot").items()}
    names = sorted(p.name for p in folder.iterdir())
    return {
        n[len("robot-") : -len(".yaml")]: folder / n
        for n in names
        if n.startswith("robot-") and n.endswith(".yaml")
    }


_KEY = re.compile(r"([A-Za-z_][\w-]*):(?:[ \t]+(.*?))?[ \t]*")
#: Scalars read as written: a double-quoted string without escapes, or one word that
#: YAML reads as a string (the words it reads as booleans or null excluded below).
_QUOTED = re.compile(r'"([^"\\]*)"(?:[ \t]+#.*)?')
_WORD = re.compile(r"([A-Za-z][\w-]*)(?:[ \t]+#.*)?")
_NOT_STRINGS = {"yes", "no", "true", "false", "on", "off", "null", "y", "n"}
_AXIS = re.compile(r"[ \t]+- \{name: ([A-Za-z]\w*)((?:, [^{}#]*)?)\}(?:[ \t]+#.*)?")


def _scalar(value: str | None) -> str | None:
    if value is None:
        return None
    m = _QUOTED.fullmatch(value) or _WORD.fullmatch(value)
    if m is None or (m.re is _WORD and m.group(1).lower() in _NOT_STRINGS):
        return None
    return m.group(1)


def read_summary(text: str, name: str) -> tuple[str, str, tuple[str, ...], str] | None:
    """(name, convention, axis names, source) of a robot file written in the plain form:
    top-level ``key: value`` lines, ``name``, ``convention`` and ``source`` one word or a
    double-quoted string without escapes, ``axes`` a list of one-line flow mappings that
    start with ``name``. ``None`` for anything else (a YAML reader must read it)."""
    top: dict[str, str | None] = {}
    axes: list[str] | None = None
    in_axes = False
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if line[0] in " \t":
            if in_axes:
                m = _AXIS.fullmatch(line)
                if m is None or "name:" in m.group(2) or m.group(1).lower() in _NOT_STRINGS:
                    return None
                assert axes is not None
                axes.append(m.group(1))
            continue
        m = _KEY.fullmatch(line)
        if m is None or m.group(1) in top:
            return None  # not a plain key line (a document marker, a merge key …), a repeat
        key, value = m.group(1), m.group(2)
        if value and value[0] in "\"'" and _QUOTED.fullmatch(value) is None:
            return None  # a quoted scalar this reader does not read (escapes, lines)
        top[key] = value
        in_axes = key == "axes" and value is None
        if in_axes:
            axes = []
    fields = {"name": name, "convention": "dh", "source": ""}
    for key in fields:
        if key in top:
            value = _scalar(top[key])
            if value is None:
                return None
            fields[key] = value
    if not axes:
        return None
    return fields["name"], fields["convention"], tuple(axes), fields["source"]


def show_robots() -> None:
    """Print the listing (rich's table, on ``sys.stdout`` as it is at the call)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=TITLE, title_justify="left")
    for column in HEADERS:
        table.add_column(column, overflow="fold")
    for row in robot_rows():
        table.add_row(*row)
    # markup off: unit brackets such as "[mm]" are text, not rich style tags
    Console(width=WIDTH, highlight=False, markup=False).print(table)
