"""``wirecal calibrate``: identify a robot from a measurement CSV."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import (
    ANGLE_HELP,
    COLUMNS_HELP,
    DECIMAL_HELP,
    LENGTH_HELP,
    SEP_HELP,
    check_decimal,
    column_mapping,
    console,
    fmt,
    out_path,
    table,
)


def _located(rig, readings):
    from wirecal.measurement import locate

    loc = locate(rig, readings)
    bad = np.flatnonzero(~loc.ok)
    if bad.size:
        raise DataError(
            f"{bad.size} row(s) could not be located from the wire readings "
            f"(first: data row {bad[0] + 1}); fix or drop them"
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
    free: list[str] | None = typer.Option(None, "--free", help="glob of parameters to free"),
    fix: list[str] | None = typer.Option(None, "--fix", help="glob of parameters to fix"),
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
    output: Path | None = typer.Option(None, "-o", "--output", help="calibrated robot YAML"),
    json_out: Path | None = typer.Option(None, "--json", help="result JSON"),
) -> None:
    """Identify the kinematic errors of ROBOT from DATA; report what the data determine."""
    from wirecal.identification import MODEL_KINDS, build_model
    from wirecal.identification import calibrate as identify
    from wirecal.io import (
        calibrated_robot,
        load_rig,
        load_robot,
        read_measurements,
        result_to_dict,
        rig_to_dict,
        save_result_json,
        save_robot,
    )

    if model not in MODEL_KINDS:
        raise DataError(f"--model: expected one of {', '.join(MODEL_KINDS)}, got {model!r}")
    if repeats not in ("average", "weight"):
        raise DataError(f"--repeats: expected 'average' or 'weight', got {repeats!r}")
    out_path(output, "-o")
    out_path(json_out, "--json")
    nominal = load_robot(robot)
    the_rig = load_rig(rig) if rig else None
    ds = read_measurements(
        data,
        nominal,
        the_rig.wire_names if the_rig else None,
        sep=sep,
        decimal=check_decimal(decimal),
        length_unit=length_unit,
        angle_unit=angle_unit,
        columns=column_mapping(columns),
        split_column=split_column,
    )
    if repeats == "average":
        ds = ds.averaged()
    cal, val = ds.calibration(), ds.validation()
    sigma = sigma_mm * 1e-3 if sigma_mm is not None else None

    def measured_points(part):
        if part.points is not None:
            return part.points
        if (
            part.readings is not None
            and the_rig is not None
            and model in ("position", "distance", "distance-all")
        ):
            return _located(the_rig, part.readings)
        return None

    res_model = build_model(
        model,
        nominal,
        cal.q,
        points=measured_points(cal),
        readings=cal.readings,
        rig=the_rig,
        sigma=sigma,
    )
    result = identify(
        res_model,
        free=free or None,
        fix=fix or None,
        method=method,
        loss=loss,
        max_nfev=max_nfev,
    )
    validation = None
    if val.n_rows:
        validation = _validate(model, nominal, result, val, measured_points, the_rig, identify)
    calibrated = calibrated_robot(result)
    extra = {"rig": rig_to_dict(the_rig)} if the_rig is not None else None
    data_dict = result_to_dict(result, dataset_file=str(data), validation=validation, extra=extra)
    if output is not None:
        save_robot(calibrated, output)
    if json_out is not None:
        save_result_json(json_out, data_dict)
    _print_summary(result, validation, output, json_out)
    if not result.success:
        console.print(f"[yellow]warning: the solver did not converge: {result.message}[/]")


def _validate(kind, nominal, result, val, measured_points, rig, identify) -> dict:
    from wirecal.evaluation import validate
    from wirecal.geometry import transform_from_pose
    from wirecal.identification import build_model

    pts = measured_points(val)
    if kind in ("position", "distance", "distance-all") and pts is not None:
        if kind == "position":
            n = result.model.n_robot
            frame_after = transform_from_pose(result.x[n : n + 6])
            frame_fit = identify(result.model, free=["rig.*"])  # registration only
            frame_before = transform_from_pose(frame_fit.x[n : n + 6])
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
    # Wire models: reading residuals at the validation poses, with the instrument
    # parameters of the calibration; "before" = nominal robot, instrument-only fit.
    vm = build_model(kind, nominal, val.q, readings=val.readings, rig=rig)
    instrument = [p for p in result.model.default_free if not p.startswith("j")]
    before_fit = identify(result.model, free=instrument) if instrument else None
    x_before = vm.x0.copy() if before_fit is None else before_fit.x
    r_before = vm.residuals(x_before)
    r_after = vm.residuals(result.x)
    from wirecal.identification import ResidualStats

    sb = ResidualStats.of(r_before, vm.row_pose, vm.n_poses)
    sa = ResidualStats.of(r_after, vm.row_pose, vm.n_poses)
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


def _print_summary(result, validation, output, json_out) -> None:
    ident = result.identifiability
    m = result.model
    console.print(
        f"[bold]{m.name}[/] model, {m.n_poses} poses, {m.n_residuals} residuals; "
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
            for stat in ("mean_mm", "max_mm", "rms_mm"):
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
        console.print(f"outlier poses (left out): {', '.join(map(str, result.outlier_poses + 1))}")
    if result.chi2:
        c = result.chi2
        console.print(
            f"χ² = {c['statistic']:.1f} on {c['dof']} dof (ratio {c['ratio']:.3f}, "
            f"p = {c['p_value']:.3g}) against the stated noise"
        )
    for p, what in ((output, "calibrated robot"), (json_out, "result")):
        if p is not None:
            console.print(f"wrote {what}: {p}")
