"""``wirecal compensate``: corrected axis values and filtered Cartesian targets for a list of
targets, with the calibrated model (DESIGN.md §4 "Compensation").

Targets file (CSV, ``,`` or ``;``; read by :func:`wirecal.io.read_targets`; leading ``#``
lines are comments and declare ``length_unit: mm|m`` and ``angle_unit: deg|rad``, else
``--length-unit``/``--angle-unit`` give them, else the command refuses)::

    # length_unit: mm, angle_unit: deg
    point,x,y,z,yaw
    P1,1500,300,500,0

* ``x, y, z`` — TCP position in the robot base frame (required);
* ``rx, ry, rz`` — flange orientation ``Rz(rz) Ry(ry) Rx(rx)`` (robots with ≥ 6 axes), or
  ``yaw`` — flange rotation about the base z axis (4-axis palletizers, SCARAs); optional:
  without them the nominal solution's orientation is kept;
* optional columns named as the robot's axes: the taught axis values, which seed the
  nominal solve (they fix the configuration of a 6-axis arm); optional ``point`` (id,
  copied to the output). Other columns are ignored (listed once in the summary).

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

from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import (
    ANGLE_HELP,
    LENGTH_HELP,
    SEP_HELP,
    check_decimal,
    console,
    fmt,
    print_ignored,
)
from wirecal.cli._outputs import check_outputs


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
        help="accept axis values outside the robot's axis limits (taught values in TARGETS, "
        "corrected values)",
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
    angle_unit: str | None = typer.Option(None, "--angle-unit", help=ANGLE_HELP),
    length_unit: str | None = typer.Option(None, "--length-unit", help=LENGTH_HELP),
) -> None:
    """Corrected axis values (calibrated IK) and filtered Cartesian targets (nominal FK).

    Corrections over --max-correction / --max-angle-correction and corrected axis values
    outside the axis limits are refused: exit 2, nothing written (unless --skip-refused).
    Rows the solver failed are written with a status and empty cells: exit code 0, or 1
    with --strict; 2 on bad input (nothing written).
    """
    from wirecal.evaluation import compensate as compensate_targets
    from wirecal.geometry import matrix_from_euler_zyx
    from wirecal.io import load_robot, read_targets, write_compensated_targets

    check_decimal(decimal)
    if decimal == "," and sep in (None, ","):
        sep = ";"
    check_outputs(
        {"-o": output}, {"TARGETS": targets, "--nominal": nominal, "--calibrated": calibrated}
    )
    if not max_correction_mm > 0:
        raise DataError(f"--max-correction: expected a length > 0 mm, got {max_correction_mm}")
    if not max_angle_correction_deg > 0:
        raise DataError(
            f"--max-angle-correction: expected an angle > 0 deg, got {max_angle_correction_deg}"
        )
    nom = load_robot(nominal)
    cal = load_robot(calibrated)
    t = read_targets(
        targets,
        nom,
        sep=sep,
        decimal=decimal,
        length_unit=length_unit,
        angle_unit=angle_unit,
        allow_out_of_limits=allow_out_of_limits,
    )
    print_ignored(t)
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
    if not comp.ok.any() and not skip_refused:
        # a file of empty cells is no corrected program: say so instead (found by review)
        first = ", ".join(sorted(set(map(str, comp.status))))
        raise DataError(
            f"{targets}: none of the {comp.ok.size} targets could be compensated (status: "
            f"{first}); nothing written — check that the calibrated robot shares the nominal's "
            "base frame (a calibration with --base measured places it in the instrument's)"
        )
    note = _plausibility_note(comp, calibrated)
    write_compensated_targets(output, nom, t, comp, ",", [note[len("warning: ") :]] if note else [])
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
