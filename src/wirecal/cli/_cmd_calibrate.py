"""``wirecal calibrate``: identify a robot from a measurement CSV.

Everything is read, checked and computed before anything is written: a bad file, a bad
option or a data set too small for the identifiable parameters leaves no output behind.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError, ModelError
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
    fmt,
    out_path,
    print_ignored,
    table,
)

POINT_MODELS = ("position", "distance", "distance-all")


def _patterns(values: list[str] | None) -> list[str] | None:
    """``--free a --free b`` or ``--free 'a,b'``: one flat list of globs."""
    if not values:
        return None
    out = [p for v in values for p in re.split(r"[,\s]+", v) if p]
    return out or None


def _located(rig, readings, file: str, rows):
    from wirecal.measurement import locate

    loc = locate(rig, readings)
    bad = np.flatnonzero(~loc.ok)
    if bad.size:
        raise DataError(
            f"{file}: row {rows[bad[0]]}: {bad.size} pose(s) could not be located from the "
            "wire readings (a position/distance model needs a located point per pose; "
            "use --model wire for incomplete readings)"
        )
    return loc.points_in_rig


@app.command()
def calibrate(
    robot: str = typer.Argument(..., help="robot YAML file or built-in name"),
    data: Path = typer.Argument(..., help="measurement CSV (axes + x,y,z or wire readings)"),
    model: str = typer.Option(
        "position",
        "--model",
        "-m",
        help="position | distance | distance-all | point-distance | wire",
    ),
    rig: str | None = typer.Option(None, "--rig", help="rig YAML file or built-in name"),
    free: list[str] | None = typer.Option(
        None, "--free", help="globs of parameters to free (repeat, or 'a,b,…')"
    ),
    fix: list[str] | None = typer.Option(
        None, "--fix", help="globs of parameters to fix (repeat, or 'a,b,…')"
    ),
    method: str = typer.Option("trf", "--method", help="trf | lm"),
    loss: str = typer.Option("linear", "--loss", help="linear | soft_l1 | huber | cauchy"),
    repeats: str = typer.Option(
        "average", "--repeats", help="repeated readings of one point id: average | weight"
    ),
    sigma_mm: float | None = typer.Option(
        None, "--sigma", help="stated measurement noise [mm] for the chi-square test"
    ),
    max_nfev: int | None = typer.Option(None, "--max-nfev", help="cap on function evaluations"),
    split_column: str = typer.Option("split", "--split-column", help="name of the split column"),
    sep: str | None = typer.Option(None, "--sep", help=SEP_HELP),
    decimal: str = typer.Option(".", "--decimal", help=DECIMAL_HELP),
    angle_unit: str | None = typer.Option(None, "--angle-unit", help=ANGLE_HELP),
    length_unit: str | None = typer.Option(None, "--length-unit", help=LENGTH_HELP),
    columns: str | None = typer.Option(None, "--columns", help=COLUMNS_HELP),
    allow_out_of_limits: bool = typer.Option(False, "--allow-out-of-limits", help=LIMITS_HELP),
    output: Path | None = typer.Option(None, "-o", "--output", help="calibrated robot YAML"),
    json_out: Path | None = typer.Option(None, "--json", help="result JSON"),
) -> None:
    """Identify the kinematic errors of ROBOT from DATA; report what the data determine."""
    import json

    from wirecal.identification import MODEL_KINDS, build_model
    from wirecal.identification import calibrate as identify
    from wirecal.io import (
        atomic_write_text,
        calibrated_robot,
        dump_robot,
        load_rig,
        load_robot,
        read_measurements,
        result_to_dict,
        rig_to_dict,
    )

    if model not in MODEL_KINDS:
        raise DataError(f"--model: expected one of {', '.join(MODEL_KINDS)}, got {model!r}")
    if repeats not in ("average", "weight"):
        raise DataError(f"--repeats: expected 'average' or 'weight', got {repeats!r}")
    if sigma_mm is not None and not sigma_mm > 0:
        raise DataError(f"--sigma: expected a noise > 0 mm, got {sigma_mm}")
    out_path(output, "-o")
    out_path(json_out, "--json")
    if output is not None and json_out is not None and output.resolve() == json_out.resolve():
        raise DataError(f"-o and --json name the same file {output}")
    nominal = load_robot(robot)
    the_rig = load_rig(rig) if rig else None
    decimal = check_decimal(decimal)
    ds = read_measurements(
        data,
        nominal,
        the_rig,
        sep=sep,
        decimal=decimal,
        length_unit=length_unit,
        angle_unit=angle_unit,
        columns=column_mapping(columns),
        split_column=split_column,
        allow_out_of_limits=allow_out_of_limits,
    )
    print_ignored(ds)
    if repeats == "average":
        ds = ds.averaged()
    cal, val = ds.calibration(), ds.validation()
    if cal.n_rows == 0:
        raise DataError(
            f"{data}: no calibration rows (every row is marked 'validation' in column "
            f"{split_column!r})"
        )
    sigma = sigma_mm * 1e-3 if sigma_mm is not None else None

    def measured_points(part):
        if part.points is not None:
            return part.points
        if part.readings is not None and the_rig is not None and model in POINT_MODELS:
            return _located(the_rig, part.readings, str(data), part.rows)
        return None

    free_p, fix_p = _patterns(free), _patterns(fix)
    try:
        res_model = build_model(
            model,
            nominal,
            cal.q,
            points=measured_points(cal),
            readings=cal.readings,
            rig=the_rig,
            sigma=sigma,
        )
        if free_p is not None:
            _check_patterns(res_model.layout, free_p, "--free")
        if fix_p is not None:
            _check_patterns(res_model.layout, fix_p, "--fix")
        result = identify(
            res_model, free=free_p, fix=fix_p, method=method, loss=loss, max_nfev=max_nfev
        )
        validation = None
        if val.n_rows:
            validation = _validate(model, nominal, result, val, measured_points, the_rig)
    except DataError as exc:
        if str(exc).startswith(str(data)):
            raise
        raise DataError(f"{data}: {exc}") from None
    calibrated = calibrated_robot(result)
    extra = {"rig": rig_to_dict(the_rig)} if the_rig is not None else None
    data_dict = result_to_dict(result, dataset_file=str(data), validation=validation, extra=extra)
    # serialise both before writing either, so no error leaves one file without the other
    robot_text = dump_robot(calibrated) if output is not None else None
    json_text = None
    if json_out is not None:
        json_text = json.dumps(data_dict, indent=1, allow_nan=False) + "\n"
    if json_text is not None:
        atomic_write_text(json_out, json_text)
    if robot_text is not None:
        atomic_write_text(output, robot_text)
    _print_summary(result, validation, output, json_out, cal.rows)
    if not result.success:
        console.print(f"warning: the solver did not converge: {result.message}")


def _check_patterns(layout, patterns: list[str], option: str) -> None:
    try:
        layout.select(patterns)
    except ModelError as exc:
        raise ModelError(
            f"{option}: {exc}; parameters are named like j1.a, j2.beta, rig.x, w1.offset"
        ) from None


def _validate(kind, nominal, result, val, measured_points, rig) -> dict:
    """Errors on the rows marked ``validation``, before (nominal robot) and after."""
    from wirecal.evaluation import validate
    from wirecal.geometry import transform_from_pose
    from wirecal.identification import ResidualStats, build_model
    from wirecal.identification import calibrate as identify

    layout, n = result.model.layout, result.model.n_robot
    # the instrument parameters the user left free: "before" re-fits only these with the
    # nominal robot (registration of the nominal model on the calibration data)
    free_names = layout.names_where(result.identifiability.free)
    instrument = [nm for nm in free_names if layout.index(nm) >= n]
    pts = measured_points(val)
    if kind in POINT_MODELS and pts is not None:
        if kind == "position":
            frame_after = transform_from_pose(result.x[n : n + 6])
            x_before = identify(result.model, free=instrument).x if instrument else result.model.x0
            frame_before = transform_from_pose(x_before[n : n + 6])
            v = validate(
                nominal,
                result.robot,
                val.q,
                pts,
                measured2base=frame_after,
                measured2base_before=frame_before,
            )
        else:
            v = validate(nominal, result.robot, val.q, pts)
        return v.as_block()
    # wire models: reading residuals at the validation poses with the instrument parameters
    # of the calibration; "before" = nominal robot with an instrument-only fit
    vm = build_model(kind, nominal, val.q, readings=val.readings, rig=rig)
    x_before = identify(result.model, free=instrument).x if instrument else result.model.x0
    sb = ResidualStats.of(vm.residuals(x_before), vm.row_pose, vm.n_poses)
    sa = ResidualStats.of(vm.residuals(result.x), vm.row_pose, vm.n_poses)
    return {
        "registration": "instrument parameters from the calibration fit",
        "quantity": "wire reading residual",
        "per_pose_before_m": sb.per_pose_rms,
        "per_pose_after_m": sa.per_pose_rms,
        "stats": {
            "reading_before": {"rms_mm": sb.rms * 1e3, "max_mm": sb.max_abs * 1e3},
            "reading_after": {"rms_mm": sa.rms * 1e3, "max_mm": sa.max_abs * 1e3},
        },
    }


def _print_summary(result, validation, output, json_out, rows_in_file) -> None:
    ident = result.identifiability
    m = result.model
    console.print(
        f"{m.name} model, {m.n_poses} poses, {m.n_residuals} residuals; "
        f"{ident.rank} identifiable of {int(ident.free.sum())} free parameters "
        f"(condition {ident.condition:.3g}, singular-value gap {ident.gap:.3g})"
    )
    rows = [
        [
            "calibration residual RMS [mm]",
            fmt(result.before.rms * 1e3),
            fmt(result.after.rms * 1e3),
        ],
        [
            "calibration residual max [mm]",
            fmt(result.before.max_abs * 1e3),
            fmt(result.after.max_abs * 1e3),
        ],
    ]
    if validation is not None:
        for key, label in (
            ("position", "validation position error"),
            ("distance", "validation distance error"),
            ("reading", "validation reading residual"),
        ):
            b, a = validation["stats"].get(f"{key}_before"), validation["stats"].get(f"{key}_after")
            if b is None:
                continue
            for stat in ("mean_mm", "max_mm", "std_mm", "rms_mm"):
                if stat in b:
                    rows.append([f"{label} {stat[:-3]} [mm]", fmt(b[stat]), fmt(a[stat])])
    console.print(table("before / after", ["quantity", "before", "after"], rows))
    prow = []
    for k in np.flatnonzero(ident.identifiable):
        name = result.layout.names[k]
        is_angle = result.layout.is_angle()[k]
        f, unit = (180 / np.pi, "deg") if is_angle else (1e3, "mm")
        if name.endswith(".scale"):
            f, unit = 1.0, "1"
        prow.append([name, unit, fmt(m.x0[k] * f), fmt(result.x[k] * f), fmt(result.std[k] * f, 5)])
    console.print(
        table(
            "identified parameters", ["name", "unit", "nominal", "identified", "std"], prow, right=2
        )
    )
    for text in ident.messages():
        console.print(f"  • {text}")
    if result.outlier_poses.size:
        shown = ", ".join(str(rows_in_file[k]) for k in result.outlier_poses)
        console.print(f"outlier poses (left out of the final fit), file rows: {shown}")
    if result.chi2:
        c = result.chi2
        console.print(
            f"χ² = {c['statistic']:.1f} on {c['dof']} dof (ratio {c['ratio']:.3f}, "
            f"p = {c['p_value']:.3g}) against the stated noise"
        )
    for p, what in ((output, "calibrated robot"), (json_out, "result")):
        if p is not None:
            console.print(f"wrote {what}: {p}")
