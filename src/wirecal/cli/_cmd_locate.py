"""``wirecal locate``: wire readings to points (x, y, z in mm) through a rig's pulley model."""

from __future__ import annotations

import dataclasses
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
from wirecal.cli._systems import require_wire_rig

_SPECIAL = ("x", "y", "z", "point", "split")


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
        load_rig,
        load_robot,
        parse_expression,
        read_header,
        read_measurements,
        write_measurements,
    )
    from wirecal.kinematics import RobotModel
    from wirecal.measurement import WireRig
    from wirecal.measurement import locate as locate_points

    if frame not in ("rig", "base"):
        raise DataError(f"--frame: expected 'rig' or 'base', got {frame!r}")
    check_decimal(decimal)
    check_outputs(
        {"-o": output}, {"RIG": rig, "DATA": data, "--robot": robot, "--columns": columns}
    )
    system = load_rig(rig)
    if isinstance(system, WireRig) and system.n_wires < 3:
        raise DataError(
            f"rig {system.name!r} has {system.n_wires} wire(s); locate needs at least 3"
        )
    the_rig = require_wire_rig(system, "locate", min_wires=3)  # a ball-bar, a point system
    mapping = column_mapping(columns)
    robot_model = None if robot is None else load_robot(robot)
    axes_spec: RobotModel | list[str]
    if robot_model is not None:
        axes_spec = robot_model
    else:
        header = read_header(data, sep)
        taken = set(the_rig.wire_names) | set(_SPECIAL)
        for source in (mapping or {}).values():  # a column, or the columns of an expression
            taken |= {source} if source in header else set(parse_expression(source).columns)
        axes_spec = [c for c in header if c not in taken]
    ds = read_measurements(
        data,
        axes_spec,
        the_rig,
        sep=sep,
        decimal=decimal,
        length_unit=length_unit,
        angle_unit=angle_unit,
        columns=mapping,
        allow_out_of_limits=allow_out_of_limits,
    )
    merged = ds.averaged()
    if merged.readings is None:
        raise DataError(f"{data}: no wire columns ({', '.join(the_rig.wire_names)})")
    print_ignored(ds)
    res = locate_points(the_rig, merged.readings, rows=merged.rows.tolist(), source=str(data))
    pts = res.points if frame == "base" else res.points_in_rig
    # the located points go as length columns: a point that could not be located is NaN
    # (empty cells), which a Dataset of measured points refuses
    located = dataclasses.replace(merged, points=None, readings=None, wire_names=())
    x, y, z = pts.T
    write_measurements(
        output,
        located,
        robot_model,  # which axes are prismatic (mm); without a robot every axis is in deg
        length_columns={"x": x, "y": y, "z": z, "residual": res.residual},
        text_columns={"status": res.status.tolist(), "reason": res.reason.tolist()},
        note=f"frame: {frame} ({the_rig.name})",
    )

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
