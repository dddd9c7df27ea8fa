"""``wirecal locate``: wire readings to points (x, y, z in mm) through a rig's pulley model."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import (
    ANGLE_HELP,
    COLUMNS_HELP,
    DECIMAL_HELP,
    LENGTH_HELP,
    LIMITS_HELP,
    SEP_HELP,
    check_decimal,
    column_mapping,
    console,
    print_ignored,
)
from wirecal.cli._outputs import check_outputs

_SPECIAL = ("x", "y", "z", "point", "split")


def _fmt(values: np.ndarray) -> list[str]:
    return ["" if v != v else repr(float(v)) for v in values.tolist()]


@app.command()
def locate(
    rig: Annotated[str, typer.Argument(help="rig YAML file or built-in name (paper-3wire, …)")],
    data: Annotated[Path, typer.Argument(help="CSV with one column per wire (readings)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="points CSV to write")],
    robot: Annotated[
        str | None,
        typer.Option(
            "--robot",
            help="robot YAML or built-in name (axis columns; default: the columns that are "
            "not wires, x/y/z, point or split)",
        ),
    ] = None,
    frame: Annotated[
        str, typer.Option("--frame", help="frame of the written points: rig | base")
    ] = "rig",
    sep: Annotated[str | None, typer.Option("--sep", help=SEP_HELP)] = None,
    decimal: Annotated[str, typer.Option("--decimal", help=DECIMAL_HELP)] = ".",
    angle_unit: Annotated[str | None, typer.Option("--angle-unit", help=ANGLE_HELP)] = None,
    length_unit: Annotated[str | None, typer.Option("--length-unit", help=LENGTH_HELP)] = None,
    columns: Annotated[str | None, typer.Option("--columns", help=COLUMNS_HELP)] = None,
    allow_out_of_limits: Annotated[
        bool, typer.Option("--allow-out-of-limits", help=LIMITS_HELP)
    ] = False,
) -> None:
    """Locate the TCP point of every pose of DATA from its wire readings.

    Rows with the same point id are averaged first (a multiplexed rig reads its routings on
    separate visits). Writes the axes, x, y, z and residual (mm), status, the reason a
    point could not be located (empty when located) and the point id.
    """
    from wirecal.io import (
        atomic_write_text,
        load_rig,
        load_robot,
        parse_expression,
        read_header,
        read_measurements,
    )
    from wirecal.measurement import locate as locate_points

    if frame not in ("rig", "base"):
        raise DataError(f"--frame: expected 'rig' or 'base', got {frame!r}")
    check_decimal(decimal)
    check_outputs(
        {"-o": output}, {"RIG": rig, "DATA": data, "--robot": robot, "--columns": columns}
    )
    the_rig = load_rig(rig)
    if getattr(the_rig, "n_wires", 0) < 3:
        raise DataError(
            f"rig {the_rig.name!r} ({the_rig.kind}) has {getattr(the_rig, 'n_wires', 0)} "
            "wire(s); locate needs at least 3"
        )
    mapping = column_mapping(columns)
    if robot is not None:
        axes_spec: object = load_robot(robot)
    else:
        header = read_header(data, sep)
        taken = set(the_rig.wire_names) | set(_SPECIAL)
        for source in (mapping or {}).values():  # a column, or the columns of an expression
            taken |= {source} if source in header else set(parse_expression(source).columns)
        axes_spec = [c for c in header if c not in taken]
    ds = read_measurements(
        data,
        axes_spec,  # type: ignore[arg-type]
        the_rig,
        sep=sep,
        decimal=decimal,
        length_unit=length_unit,
        angle_unit=angle_unit,
        columns=mapping,
        allow_out_of_limits=allow_out_of_limits,
    )
    if ds.readings is None:
        raise DataError(f"{data}: no wire columns ({', '.join(the_rig.wire_names)})")
    print_ignored(ds)
    merged = ds.averaged()
    res = locate_points(the_rig, merged.readings, rows=merged.rows.tolist(), source=str(data))
    pts = res.points if frame == "base" else res.points_in_rig
    robot_model = axes_spec if robot is not None else None
    revolute = (
        robot_model.revolute_axes  # type: ignore[union-attr]
        if robot_model is not None
        else np.ones(merged.n_axes, dtype=bool)
    )
    q_out = merged.q / np.where(revolute, np.pi / 180.0, 1e-3)
    header = [*merged.axis_names, "x", "y", "z", "residual", "status", "reason", "point"]
    cols = [_fmt(c) for c in q_out.T]
    cols += [_fmt(c) for c in (pts * 1e3).T]
    cols.append(_fmt(res.residual * 1e3))
    cols.append(res.status.tolist())
    cols.append(res.reason.tolist())
    cols.append([str(v) for v in merged.point_ids.tolist()])
    if np.any(merged.split != ""):
        header.append("split")
        cols.append(merged.split.tolist())
    text = io.StringIO()
    text.write(f"# length_unit: mm, angle_unit: deg, frame: {frame} ({the_rig.name})\n")
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(zip(*cols, strict=True))
    atomic_write_text(output, text.getvalue())

    ok = res.ok
    console.print(
        f"located {int(ok.sum())} of {len(ok)} points ({ds.n_rows} rows) with rig "
        f"{the_rig.name!r}; frame {frame}; wrote {output}"
    )
    if ok.any():
        console.print(
            f"residual max {np.nanmax(res.residual[ok]) * 1e3:.4f} mm, "
            f"dilution max {np.nanmax(res.dilution[ok]):.2f} mm/mm"
        )
    failed = np.flatnonzero(~ok)
    for status in ("too_few_readings", "not_converged", "off_side", "ambiguous"):
        n = int(np.sum(res.status == status))
        if n:
            console.print(f"{n} point(s) {status.replace('_', ' ')} (status and reason columns)")
    for i in failed[:5]:
        console.print(f"  point {merged.point_ids[i]} (line {merged.rows[i]}): {res.reason[i]}")
    if failed.size > 5:
        console.print(f"  … and {failed.size - 5} more")
