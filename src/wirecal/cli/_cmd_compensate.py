"""``wirecal compensate``: corrected axis values and filtered Cartesian targets for a list of
targets, with the calibrated model (DESIGN.md §4 "Compensation").

Targets file (CSV, ``,`` or ``;``; leading ``#`` lines are comments and may declare
``length_unit: mm|m`` and ``angle_unit: deg|rad``, default mm and deg)::

    # length_unit: mm, angle_unit: deg
    point,x,y,z,yaw
    P1,1500,300,500,0

* ``x, y, z`` — TCP position in the robot base frame (required);
* ``rx, ry, rz`` — flange orientation ``Rz(rz) Ry(ry) Rx(rx)`` (robots with ≥ 6 axes), or
  ``yaw`` — flange rotation about the base z axis (4-axis palletizers, SCARAs); optional:
  without them the nominal solution's orientation is kept;
* optional columns named as the robot's axes: the taught axis values, which seed the
  nominal solve (they fix the configuration of a 6-axis arm); optional ``point`` (id,
  copied to the output). Other columns are ignored.

Output (written atomically, mm and deg): ``row`` (line of the target in its file),
``point`` (if given), the corrected axis values, the filtered target ``x, y, z`` (and
``rx, ry, rz`` or ``yaw``) = nominal FK of the corrected axes, ``status``,
``residual_mm`` (remaining position error of the calibrated model), ``shift_mm``
(|filtered − target|, the size of the correction) and, where the orientation is matched,
``shift_deg`` (the orientation correction).

Limits (library: :func:`wirecal.evaluation.compensate`): a correction larger than
``--max-correction`` (10 mm) or ``--max-angle-correction`` (1 deg), or corrected axis
values outside the robot's axis limits, mean a calibrated model that must not drive the
robot (a frame or tool absorbed into the robot, bad data). Such rows are *refused*: the
command exits 2 with one line naming the file, line, target and reason, and writes
nothing. Larger corrections are allowed deliberately with a larger ``--max-correction``
(``inf`` turns the check off), axis values outside the limits with
``--allow-out-of-limits``; ``--skip-refused`` writes the file anyway with the refused rows
emptied and their status (``correction_too_large``, ``joint_limits``).

Rows the solver could not compensate (status ``unreachable``, ``not_converged``) are
written with empty axis and target cells: a calibration engineer gets the whole table
back, sees which rows failed and why, and cannot send a half-solved row to the robot by
mistake. The command warns on stderr with their count; the exit code is 0 unless
``--strict`` is given, then 1 if any row failed (the file is written either way).

A calibrated robot file whose ``identification.plausibility`` block says ``ok: false``
(written by ``wirecal calibrate``) is flagged on stderr and in a comment line of the
output. Bad input (missing columns, non-numeric cells) exits 2 naming the file, line and
column, and writes nothing.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError, FileFormatError
from wirecal.cli._app import app
from wirecal.cli._common import SEP_HELP, check_decimal, console, fmt, out_path

_UNIT_RE = re.compile(r"\b(length_unit|angle_unit)\s*[:=]\s*([A-Za-z]+)")
_POSITION = ("x", "y", "z")
_ROTATION = ("rx", "ry", "rz")


@dataclass(frozen=True)
class _Targets:
    positions: np.ndarray  # (n, 3) [m]
    rotations: np.ndarray | None  # (n, 3) rx, ry, rz [rad]
    yaw: np.ndarray | None  # (n,) [rad]
    q0: np.ndarray | None  # (n, n_axes) [rad or m]
    point: list[str] | None
    rows: list[int]


def _read_targets(path: Path, robot, sep: str | None, decimal: str) -> _Targets:
    from wirecal.io import angle_factor, length_factor

    file = str(path)
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise FileFormatError(f"{file}: file not found") from None
    except UnicodeDecodeError:
        raise FileFormatError(f"{file}: not a UTF-8 text file") from None
    units = {"length_unit": "mm", "angle_unit": "deg"}
    start = 0
    while start < len(lines) and (not lines[start].strip() or lines[start].lstrip()[:1] == "#"):
        for key, value in _UNIT_RE.findall(lines[start]):
            units[key] = value
        start += 1
    if start == len(lines):
        raise FileFormatError(f"{file}: empty file; expected a header row with x, y, z")
    lf = length_factor(units["length_unit"], f"{file}: length_unit")
    af = angle_factor(units["angle_unit"], f"{file}: angle_unit")
    header_line = lines[start]
    if sep is None:
        sep = max((";", ",", "\t"), key=header_line.count)
    header = [h.strip() for h in next(csv.reader([header_line], delimiter=sep))]
    where = f"{file}: row {start + 1} (header)"
    col = {name: k for k, name in enumerate(header)}
    missing = [c for c in _POSITION if c not in col]
    if missing:
        raise FileFormatError(
            f"{where}: missing column(s) {', '.join(missing)}; a target needs x, y, z "
            f"[{units['length_unit']}] in the base frame"
        )
    rot_cols = [c for c in _ROTATION if c in col]
    if rot_cols and len(rot_cols) < 3:
        raise FileFormatError(
            f"{where}: orientation needs all of rx, ry, rz; missing "
            f"{', '.join(c for c in _ROTATION if c not in col)}"
        )
    if rot_cols and "yaw" in col:
        raise FileFormatError(f"{where}: give either rx, ry, rz or yaw, not both")
    axis_cols = [a for a in robot.axis_names if a in col]
    if axis_cols and len(axis_cols) < robot.n_axes:
        absent = [a for a in robot.axis_names if a not in col]
        raise FileFormatError(
            f"{where}: start axis values need every axis of robot {robot.name!r}; "
            f"missing {', '.join(absent)}"
        )
    body = [
        (k + 1, cells)
        for k, cells in enumerate(csv.reader(lines, delimiter=sep))
        if k > start and cells and any(c.strip() for c in cells) and cells[0].lstrip()[:1] != "#"
    ]
    if not body:
        raise FileFormatError(f"{where}: no data rows after the header")

    def number(row: int, cells: list[str], name: str, what: str) -> float:
        text = cells[col[name]].strip()
        if decimal == ",":
            text = text.replace(",", ".")
        try:
            value = float(text)
        except ValueError:
            got = repr(cells[col[name]].strip()) if text else "an empty cell"
            raise FileFormatError(
                f"{file}: row {row}, column {name!r}: expected a number ({what}), got {got}"
            ) from None
        if not math.isfinite(value):
            raise FileFormatError(
                f"{file}: row {row}, column {name!r}: expected a finite number ({what}), "
                f"got {text!r}"
            )
        return value

    pos, rot, yaw, q0, point = [], [], [], [], []
    revolute = robot.revolute_axes
    for row, cells in body:
        if len(cells) != len(header):
            raise FileFormatError(
                f"{file}: row {row}: expected {len(header)} cells as in the header "
                f"(separator {sep!r}), got {len(cells)}"
            )
        pos.append([number(row, cells, c, "target position") * lf for c in _POSITION])
        if rot_cols:
            rot.append([number(row, cells, c, "target orientation") * af for c in _ROTATION])
        if "yaw" in col:
            yaw.append(number(row, cells, "yaw", "target flange yaw") * af)
        if axis_cols:
            q0.append(
                [
                    number(row, cells, a, "start axis value") * (af if revolute[k] else lf)
                    for k, a in enumerate(robot.axis_names)
                ]
            )
        if "point" in col:
            point.append(cells[col["point"]].strip())
    return _Targets(
        positions=np.array(pos),
        rotations=np.array(rot) if rot_cols else None,
        yaw=np.array(yaw) if "yaw" in col else None,
        q0=np.array(q0) if axis_cols else None,
        point=point if "point" in col else None,
        rows=[row for row, _ in body],
    )


def _cells(values: np.ndarray, ok: np.ndarray) -> list[list[str]]:
    """Columns of text, shape (n_columns, n_rows); empty where not ``ok``."""
    return [
        [repr(float(v)) if good else "" for v, good in zip(col, ok, strict=True)]
        for col in values.T.tolist()
    ]


def _write(path: Path, robot, targets: _Targets, comp, sep: str, notes: list[str]) -> None:
    from wirecal.geometry import pose_from_transform, transform_from_rotation_translation
    from wirecal.io import atomic_write_text

    ok = comp.ok
    solved = ok | comp.refused  # the solve converged: the correction size is known
    n = len(targets.rows)
    header = ["row"]
    columns: list[list[str]] = [[str(r) for r in targets.rows]]
    if targets.point is not None:
        header.append("point")
        columns.append(targets.point)
    revolute = robot.revolute_axes
    header += list(robot.axis_names)
    columns += _cells(comp.q * np.where(revolute, 180.0 / np.pi, 1e3), ok)
    header += list(_POSITION)
    columns += _cells(comp.filtered_positions * 1e3, ok)
    if comp.orientation == "rotation":
        poses = pose_from_transform(
            transform_from_rotation_translation(comp.filtered_rotations, np.zeros((n, 3)))
        )
        header += list(_ROTATION)
        columns += _cells(np.degrees(poses[:, 3:]), ok)
    elif comp.orientation == "yaw":
        header.append("yaw")
        columns += _cells(np.degrees(comp.filtered_yaw)[:, None], ok)
    header.append("status")
    columns.append([str(s) for s in comp.status])
    header.append("residual_mm")
    columns += _cells(comp.position_error[:, None] * 1e3, np.isfinite(comp.position_error))
    header.append("shift_mm")
    columns += _cells(comp.correction[:, None] * 1e3, solved)
    if comp.orientation != "position":
        header.append("shift_deg")
        columns += _cells(np.degrees(comp.angle_correction)[:, None], solved)

    def quote(cell: str) -> str:
        return '"' + cell.replace('"', '""') + '"' if any(c in cell for c in sep + '"\n') else cell

    lines = ["# length_unit: mm, angle_unit: deg", *(f"# {note}" for note in notes)]
    lines.append(sep.join(header))
    lines += [sep.join(quote(c) for c in row) for row in zip(*columns, strict=True)]
    atomic_write_text(path, "\n".join(lines) + "\n")


def _plausibility_note(comp, calibrated: str) -> str | None:
    """One line for a calibrated robot that failed its plausibility check, else None."""
    if not comp.plausibility_failed:
        return None
    summary = " ".join(str(comp.plausibility.get("summary") or "").split())
    flags = comp.plausibility.get("flags")
    names = (
        [str(f.get("name")) for f in flags if isinstance(f, dict)]
        if isinstance(flags, list)
        else []
    )
    listed = f" ({', '.join(names[:6])}{', …' if len(names) > 6 else ''})" if names else ""
    return f"warning: calibrated robot {calibrated} failed its plausibility check{listed}" + (
        f": {summary}" if summary else ""
    )


def _refusal_hint(comp) -> str:
    kinds = set(comp.status[comp.refused].tolist())
    hints = []
    if "correction_too_large" in kinds:
        hints.append("allow larger corrections with --max-correction MM (inf: any)")
    if "joint_limits" in kinds:
        hints.append("axis values outside the limits with --allow-out-of-limits")
    return (
        "; check the calibration, or deliberately "
        + " and ".join(hints)
        + ", or write the other rows with --skip-refused"
    )


@app.command()
def compensate(
    targets: Path = typer.Argument(..., help="targets CSV: x,y,z [mm] (+ rx,ry,rz or yaw [deg])"),
    nominal: str = typer.Option(..., "--nominal", help="nominal robot YAML or built-in name"),
    calibrated: str = typer.Option(..., "--calibrated", help="calibrated robot YAML"),
    output: Path = typer.Option(..., "-o", "--output", help="corrected targets CSV to write"),
    max_correction_mm: float = typer.Option(
        10.0,
        "--max-correction",
        help="largest position correction |filtered − target| accepted, in mm; larger ones "
        "are refused (exit 2); inf accepts any",
    ),
    max_angle_correction_deg: float = typer.Option(
        1.0,
        "--max-angle-correction",
        help="largest orientation correction accepted, in deg; inf accepts any",
    ),
    allow_out_of_limits: bool = typer.Option(
        False,
        "--allow-out-of-limits",
        metavar="",
        help="accept corrected axis values outside the robot's axis limits",
    ),
    skip_refused: bool = typer.Option(
        False,
        "--skip-refused",
        metavar="",
        help="write the file even if rows are refused: their cells empty, the status says why",
    ),
    strict: bool = typer.Option(
        False,
        "--strict",
        metavar="",
        help="exit with code 1 if any target could not be compensated",
    ),
    sep: str | None = typer.Option(None, "--sep", help=SEP_HELP),
    decimal: str = typer.Option(".", "--decimal", help="decimal mark of TARGETS: '.' or ','"),
) -> None:
    """Corrected axis values (calibrated IK) and filtered Cartesian targets (nominal FK).

    Corrections over --max-correction / --max-angle-correction and corrected axis values
    outside the axis limits are refused: exit 2, nothing written (unless --skip-refused).
    Rows the solver failed are written with a status and empty cells: exit code 0, or 1
    with --strict; 2 on bad input (nothing written).
    """
    from wirecal.evaluation import compensate as compensate_targets
    from wirecal.geometry import matrix_from_euler_zyx
    from wirecal.io import load_robot

    check_decimal(decimal)
    if decimal == "," and sep in (None, ","):
        sep = ";"
    out_path(output, "-o")
    if not max_correction_mm > 0:
        raise DataError(f"--max-correction: expected a length > 0 mm, got {max_correction_mm}")
    if not max_angle_correction_deg > 0:
        raise DataError(
            f"--max-angle-correction: expected an angle > 0 deg, got {max_angle_correction_deg}"
        )
    nom = load_robot(nominal)
    cal = load_robot(calibrated)
    t = _read_targets(targets, nom, sep, decimal)
    rotations = None
    if t.rotations is not None:
        if nom.n_axes < 6:
            raise DataError(
                f"{targets}: columns rx, ry, rz: robot {nom.name!r} has {nom.n_axes} axes, a "
                "full orientation needs at least 6; give a 'yaw' column instead"
            )
        rotations = matrix_from_euler_zyx(t.rotations[:, 0], t.rotations[:, 1], t.rotations[:, 2])
    if t.yaw is not None and nom.n_axes < 4:
        raise DataError(f"{targets}: column 'yaw': robot {nom.name!r} has fewer than 4 axes")
    comp = compensate_targets(
        nom,
        cal,
        t.positions,
        rotations=rotations,
        yaw=t.yaw,
        q0=t.q0,
        max_correction=max_correction_mm * 1e-3,
        max_angle_correction=float(np.radians(max_angle_correction_deg)),
        allow_out_of_limits=allow_out_of_limits,
    )
    refusal = comp.refusal_message(source=str(targets), lines=t.rows, labels=t.point, robot=cal)
    if refusal is not None and not skip_refused:
        raise DataError(refusal + _refusal_hint(comp))
    note = _plausibility_note(comp, calibrated)
    _write(output, nom, t, comp, ",", [note[len("warning: ") :]] if note else [])
    ok = comp.ok
    shift = comp.correction[ok] * 1e3
    orient = {
        "rotation": "orientation",
        "yaw": "flange yaw",
        "position": "position only",
    }[comp.orientation]
    kept = "" if comp.orientation_given or comp.orientation == "position" else " (nominal's)"
    console.print(
        f"{int(ok.sum())} of {ok.size} targets compensated ({orient}{kept}); correction "
        f"max {fmt(shift.max() if shift.size else None, 3)} mm, "
        f"mean {fmt(shift.mean() if shift.size else None, 3)} mm, limit {max_correction_mm:g} mm"
    )
    if allow_out_of_limits and not np.all(comp.within_limits[ok]):
        console.print(
            f"{int((ok & ~comp.within_limits).sum())} of {ok.size} targets keep axis values "
            "outside the axis limits (--allow-out-of-limits)"
        )
    console.print(f"wrote {output}")
    if note is not None:
        typer.echo(note, err=True)
    if not ok.all():
        bad = np.flatnonzero(~ok)
        listed = ", ".join(f"{t.rows[k]} ({comp.status[k]})" for k in bad[:5])
        more = f" and {bad.size - 5} more" if bad.size > 5 else ""
        typer.echo(
            f"warning: {bad.size} of {ok.size} targets could not be compensated "
            f"(lines {listed}{more}); their cells are empty",
            err=True,
        )
        if strict:
            raise typer.Exit(1)
