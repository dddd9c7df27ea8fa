"""``wirecal robots``: the built-in robot listing, without typer (issue 17.1).

The rows come from the files (:func:`wirecal.library.robot_summary`), a model is built
only for a file that states its axes implicitly. Printed by rich (a terminal) or, for
plain output, by :mod:`wirecal.cli._plain` in rich's layout without importing rich.
"""

from __future__ import annotations

import sys

#: Title, columns and console width of the listing.
TITLE = "built-in robots"
HEADERS = ("name", "convention", "axes", "source")
WIDTH = 120


def robot_rows() -> list[tuple[str, str, str, str]]:
    """One row per built-in robot: name, convention, axes (count and names), source."""
    from wirecal.library import RobotSummary, builtin_files, robot_summary

    rows = []
    for name in builtin_files("robot"):
        row = robot_summary(name)  # from the file; the model only when it is implicit
        if row is None:
            from wirecal.io import load_robot

            m = load_robot(name)
            row = RobotSummary(m.name, m.convention, m.axis_names, m.source)
        axes = f"{len(row.axis_names)} ({', '.join(row.axis_names)})"
        rows.append((name, row.convention, axes, row.source))
    return rows


def show_robots(plain: bool) -> None:
    """Print the listing; ``plain``: the output is no terminal (rich would not style it)."""
    rows = robot_rows()
    if plain:
        from wirecal.cli._plain import HEAVY_HEAD, Column, Table, printable

        if all(printable(cell) for row in rows for cell in (*row, *HEADERS, TITLE)):
            columns = [Column(h, overflow="fold") for h in HEADERS]
            table = Table(columns, rows, box=HEAVY_HEAD, title=TITLE)
            sys.stdout.write("\n".join(table.render(WIDTH)) + "\n")
            return
    print_rich(rows)


def print_rich(rows: list[tuple[str, str, str, str]]) -> None:
    """The listing printed by rich (what a terminal shows, styles included)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=TITLE, title_justify="left")
    for column in HEADERS:
        table.add_column(column, overflow="fold")
    for row in rows:
        table.add_row(*row)
    # markup off: unit brackets such as "[mm]" are text, not rich style tags
    Console(width=WIDTH, highlight=False, markup=False).print(table)
