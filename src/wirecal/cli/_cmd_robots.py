"""``wirecal robots``, ``wirecal rigs``, ``wirecal show ROBOT|RIG`` and
``wirecal fk ROBOT AXES.csv -o POSES.csv``.

mm and degrees exist here (the CLI edge) only; the library is called in SI units.
The module imports numpy and the library inside the commands. ``wirecal robots`` is
:mod:`wirecal.cli._robots_list` (the entry point runs it without typer, issue 17.1).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table

from wirecal.cli._app import app
from wirecal.cli._common import ANGLE_HELP, LENGTH_HELP, LIMITS_HELP, print_ignored
from wirecal.cli._outputs import check_outputs

if TYPE_CHECKING:
    from wirecal.kinematics import RobotModel
    from wirecal.measurement import BallBar, MeasurementSystem, WireNoise

_MM = 1e-3  # m per mm
_DEG = math.pi / 180.0  # rad per degree
_POSE_COLUMNS = ("x", "y", "z", "rx", "ry", "rz")
_RobotArg = Annotated[str, typer.Argument(help="Built-in robot name or path to a robot YAML file.")]
_ShowArg = Annotated[
    str,
    typer.Argument(
        help="Built-in robot or rig name (see `wirecal robots`, `wirecal rigs`) or a "
        "robot or rig YAML file."
    ),
]


def _console() -> Console:
    # created per call so that the current sys.stdout is used (tests capture it)
    # markup off: unit brackets such as "[mm]" are text, not rich style tags
    return Console(width=120, highlight=False, markup=False)


def _fixed(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, without a minus sign on a rounded zero."""
    text = f"{value:.{digits}f}"
    return text.lstrip("-") if float(text) == 0.0 else text


def _fmt(value: float, digits: int = 3) -> str:
    """Compact number for tables: trailing zeros dropped, ``inf`` for no limit."""
    if math.isinf(value):
        return "-inf" if value < 0 else "inf"
    text = _fixed(value, digits)
    return text.rstrip("0").rstrip(".") if "." in text else text


@app.command("robots")
def robots_command() -> None:
    """List the built-in robots (name, DH convention, axes, source of the table)."""
    from wirecal.cli._robots_list import show_robots

    show_robots()


def _dh_table(robot: RobotModel) -> Table:
    if robot.convention == "urdf":  # joint origins, not a DH table
        from wirecal.cli._urdf_table import urdf_joint_table

        return urdf_joint_table(robot, _fmt)
    mdh = robot.convention == "mdh"
    title = (
        "modified DH (Craig): T = Rx(alpha) Tx(a) Ry(beta) Rz(theta) Tz(d); a, alpha of row i "
        "are a_(i-1), alpha_(i-1)"
        if mdh
        else "standard DH: T = Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta)"
    )
    table = Table(title=title, title_justify="left")
    for column in ("", "joint", "kind", "a [mm]", "d [mm]", "alpha [deg]", "theta [deg]"):
        table.add_column(column, justify="left" if column in ("", "joint", "kind") else "right")
    table.add_column("beta [deg]", justify="right")
    for i, j in enumerate(robot.joints):
        table.add_row(
            f"j{i + 1}",
            j.name,
            j.kind,
            _fmt(j.a / _MM),
            _fmt(j.d / _MM),
            _fmt(j.alpha / _DEG, 4),
            _fmt(j.theta / _DEG, 4),
            _fmt(j.beta / _DEG, 4),
        )
    return table


def _axis_table(robot: RobotModel) -> Table:
    table = Table(title="axes", title_justify="left")
    for column in ("axis", "kind", "lower", "upper", "unit"):
        table.add_column(column, justify="right" if column in ("lower", "upper") else "left")
    for axis, revolute in zip(robot.axes, robot.revolute_axes, strict=True):
        factor, unit = (_DEG, "deg") if revolute else (_MM, "mm")
        lo, hi = axis.limits
        table.add_row(
            axis.name,
            "revolute" if revolute else "prismatic",
            _fmt(lo / factor),
            _fmt(hi / factor),
            unit,
        )
    return table


def _coupling_lines(robot: RobotModel) -> list[str]:
    import numpy as np

    lines = []
    c = robot.coupling_matrix
    for i, (joint, row) in enumerate(zip(robot.joints, c, strict=True)):
        var, factor, unit = ("theta", _DEG, "deg") if joint.kind == "revolute" else ("d", _MM, "mm")
        offset = joint.theta if joint.kind == "revolute" else joint.d
        terms = "".join(
            f" {'+' if row[k] >= 0 else '-'} {'' if abs(row[k]) == 1 else f'{abs(row[k]):g}·'}"
            f"{robot.axes[k].name}"
            for k in np.flatnonzero(row)
        )
        lines.append(f"j{i + 1} ({joint.name}): {var} = {_fmt(offset / factor, 4)} {unit}{terms}")
    return lines


def _is_rig(spec: str) -> bool:
    """Whether ``spec`` names a rig (built-in name, or a YAML file with ``wires``)."""
    from wirecal.io import builtin_rig_names, builtin_robot_names, read_yaml, system_file_kinds

    if spec in builtin_robot_names():
        return False
    if spec in builtin_rig_names():
        return True
    path = Path(spec)
    if path.is_file():
        data = read_yaml(path)
        return (
            isinstance(data, dict)
            and ("wires" in data or data.get("kind") in system_file_kinds())
            and "joints" not in data
        )
    return False


@app.command("rigs")
def rigs_command() -> None:
    """List the built-in measurement systems: wire rigs and ball-bars (name, kind, readings,
    pulley radius, sensor range, side)."""
    from wirecal.io import builtin_rig_names, load_rig
    from wirecal.measurement import WireRig

    table = Table(title="built-in rigs", title_justify="left")
    for column in (
        "name",
        "kind",
        "readings",
        "sensors",
        "pulley radius [mm]",
        "range [mm]",
        "side",
    ):
        table.add_column(column, overflow="fold")
    for name in builtin_rig_names():
        rig = load_rig(name)
        sensors, radii, side = "1", "—", "—"  # a system without wires (a ball-bar)
        if isinstance(rig, WireRig):
            sensors = str(len({w.sensor for w in rig.wires}))
            radii = ", ".join(sorted({_fmt(w.radius / _MM) for w in rig.wires}))
            side = "+z" if rig.side > 0 else "-z"
        table.add_row(
            name,
            rig.kind,
            f"{rig.n_readings} ({', '.join(rig.reading_names)})",
            sensors,
            radii,
            _range_text(rig),
            side,
        )
    _console().print(table)


def _range_text(rig: MeasurementSystem) -> str:
    lo, hi = rig.reading_range
    return f"{_fmt(lo / _MM)} … {_fmt(hi / _MM)}"


def _show_ballbar(bar: BallBar) -> None:
    console = _console()
    console.print(f"{bar.name}  (telescoping ball-bar, reading {bar.reading!r})", style="bold")
    console.print(
        f"pivot (ball centre in the robot base frame) [mm]: "
        f"[{', '.join(_fmt(v / _MM) for v in bar.pivot)}]"
    )
    console.print(
        f"reading = offset + scale · |TCP − pivot|; offset {_fmt(bar.offset / _MM)} mm, "
        f"scale {_fmt(bar.scale, 6)}"
    )
    console.print(f"telescoping stroke (bar length) [mm]: {_range_text(bar)}")
    console.print(f"parameters: {', '.join(bar.parameter_names)}")
    _show_noise(bar.noise)


def _show_rig(rig: MeasurementSystem) -> None:
    from wirecal.measurement import BallBar, WireRig

    if isinstance(rig, BallBar):
        _show_ballbar(rig)
        return
    if not isinstance(rig, WireRig):  # any other system: its file form, its parameters
        from wirecal.io import dump_rig

        console = _console()
        console.print(f"{rig.name}  ({rig.kind}, readings {', '.join(rig.reading_names)})")
        console.print(dump_rig(rig).rstrip(), markup=False)
        console.print(f"parameters: {', '.join(rig.parameter_names)}")
        return
    console = _console()
    console.print(
        f"{rig.name}  ({rig.n_wires} wire{'s' if rig.n_wires != 1 else ''})", style="bold"
    )
    place = [
        *(_fmt(v / _MM) for v in rig.rig2base[:3]),
        *(_fmt(v / _DEG, 4) for v in rig.rig2base[3:]),
    ]
    console.print(
        f"placement (rig2base, x y z [mm], rx ry rz [deg], Trans·Rz·Ry·Rx): [{', '.join(place)}]"
    )
    side = "+z" if rig.side > 0 else "-z"
    console.print(f"side: {side} (located points lie on this side of the rig's xy-plane)")
    console.print(f"sensor range (stroke) of a reading [mm]: {_range_text(rig)}")
    table = Table(title="wires (rig frame)", title_justify="left")
    for column in (
        "wire",
        "sensor",
        "anchor [mm]",
        "axis (unit)",
        "pulley radius [mm]",
        "offset [mm]",
        "scale",
    ):
        table.add_column(column, justify="left" if column in ("wire", "sensor") else "right")
    for w in rig.wires:
        table.add_row(
            w.name,
            w.sensor,
            ", ".join(_fmt(v / _MM) for v in w.anchor),
            ", ".join(_fmt(v, 4) for v in w.axis),
            _fmt(w.radius / _MM),
            _fmt(w.offset / _MM),
            _fmt(w.scale, 6),
        )
    console.print(table)
    _show_noise(rig.noise)


def _show_noise(n: WireNoise | None) -> None:
    import numpy as np

    console = _console()
    if n is not None:
        parts = [
            f"{label} {', '.join(_fmt(float(v) / _MM, 4) for v in np.atleast_1d(value))}"
            for label, value in (
                ("sigma", n.sigma),
                ("linearity", n.linearity),
                ("resolution", n.resolution),
            )
        ]
        console.print(f"noise [mm]: {'; '.join(parts)}")
    else:
        console.print("noise: not stated")


@app.command("show")
def show_command(
    robot: _ShowArg,
) -> None:
    """Show a robot (DH table, axes and limits, coupling, tool, base, structure, TCP at zero)
    or a rig (placement, side, sensor range, wires with anchors, axes, pulley radii)."""
    import numpy as np

    from wirecal.io import load_rig, load_robot
    from wirecal.kinematics import describe_structure, edge_unit, tcp_positions

    if _is_rig(robot):
        _show_rig(load_rig(robot))
        return
    model = load_robot(robot)
    console = _console()
    console.print(f"{model.name}  ({model.n_joints} joints, {model.n_axes} axes)", style="bold")
    if model.source:
        console.print(f"source: {model.source}")
    for key in ("assumed", "notes"):
        if key in model.metadata:
            console.print(f"{key}: {' '.join(str(model.metadata[key]).split())}")
    console.print(_dh_table(model))
    console.print(_axis_table(model))
    console.print("coupling (joint variable from the axes):")
    for line in _coupling_lines(model):
        console.print(f"  {line}")
    if model.terms:  # joint error terms beyond geometry (kinematics.JOINT_TERMS)
        shown = []
        for n, v in model.terms:
            unit, f = edge_unit(n)
            shown.append(f"{n} = {v * f:.6g}" + ("" if unit == "1" else f" {unit}"))
        console.print(f"joint error terms: {', '.join(shown)}")
    tool = ", ".join(_fmt(v / _MM) for v in model.tool)
    console.print(f"tool (TCP in the flange frame) [mm]: [{tool}]")
    base = [*(_fmt(v / _MM) for v in model.base[:3]), *(_fmt(v / _DEG, 4) for v in model.base[3:])]
    console.print(
        f"base (base2world, x y z [mm], rx ry rz [deg], Trans·Rz·Ry·Rx): [{', '.join(base)}]"
    )
    notes = describe_structure(model)
    console.print("structure:" if notes else "structure: no parallel, coupled or fixed joints")
    for note in notes:
        console.print(f"  - {note}")
    tcp = tcp_positions(model, np.zeros((1, model.n_axes)))[0] / _MM
    console.print(f"TCP at all axes zero [mm]: ({', '.join(_fixed(v, 3) for v in tcp)})")


@app.command("fk")
def fk_command(
    robot: _RobotArg,
    axes_csv: Annotated[
        Path,
        typer.Argument(
            help="CSV with one column per axis (named as in the robot), ',' or ';' separated."
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Poses CSV to write.")],
    angle_unit: Annotated[str | None, typer.Option("--angle-unit", help=ANGLE_HELP)] = None,
    length_unit: Annotated[str | None, typer.Option("--length-unit", help=LENGTH_HELP)] = None,
    allow_out_of_limits: Annotated[
        bool, typer.Option("--allow-out-of-limits", help=LIMITS_HELP)
    ] = False,
) -> None:
    """Forward kinematics: TCP position x, y, z in mm and flange orientation rx, ry, rz in
    degrees (Trans·Rz·Ry·Rx) for every row of AXES.csv. Prismatic axis columns are in mm."""
    import numpy as np

    from wirecal.geometry import pose_from_transform
    from wirecal.io import load_robot, read_axes, write_poses
    from wirecal.kinematics import tcp_poses

    check_outputs({"-o": output}, {"ROBOT": robot, "AXES.csv": axes_csv})
    model = load_robot(robot)
    axes = read_axes(
        axes_csv,
        model,
        angle_unit=angle_unit,
        length_unit=length_unit,
        allow_out_of_limits=allow_out_of_limits,
    )
    print_ignored(axes)
    pose_si = pose_from_transform(tcp_poses(model, axes.q))
    write_poses(output, pose_si)  # x, y, z [mm], rx, ry, rz [deg], as the unit line says
    pose = pose_si / np.array([_MM] * 3 + [_DEG] * 3)
    table = Table(
        title=f"{len(pose)} poses of {model.name} written to {output} (first {min(5, len(pose))})",
        title_justify="left",
    )
    for column, unit in zip(_POSE_COLUMNS, ("mm",) * 3 + ("deg",) * 3, strict=True):
        table.add_column(f"{column} [{unit}]", justify="right")
    for row in pose[:5]:
        table.add_row(*(_fixed(v, 3) for v in row))
    _console().print(table)
