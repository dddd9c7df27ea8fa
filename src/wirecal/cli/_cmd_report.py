"""``wirecal report``: the self-contained HTML report of one or more result JSON files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from wirecal.cli._app import app
from wirecal.cli._outputs import check_outputs
from wirecal.io import load_result_json
from wirecal.report import write_report


@app.command()
def report(
    results: Annotated[
        list[Path],
        typer.Argument(help="Result JSON files (wirecal-result/1) written by calibrate or demo."),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="HTML file to write.")],
    title: Annotated[str, typer.Option("--title", help="Page title.")] = (
        "wirecal calibration report"
    ),
) -> None:
    """Write a self-contained HTML report (figures embedded, opens offline)."""
    check_outputs({"-o": output}, {f"RESULTS[{i}]": p for i, p in enumerate(results)})
    data = [load_result_json(p) for p in results]
    write_report(output, data, title)
    size_kb = output.stat().st_size / 1024
    n = len(data)
    typer.echo(f"wrote {output} ({n} result{'s' if n > 1 else ''}, {size_kb:.0f} kB)")
