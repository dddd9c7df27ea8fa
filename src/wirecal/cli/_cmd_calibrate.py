"""``wirecal calibrate``: identify a robot from a measurement CSV.

Everything is read, checked and computed before anything is written: a bad file, a bad
option or a data set too small for the identifiable parameters leaves no output behind. A
result that did not converge, or whose standard deviations exceed the parameters'
tolerances, is not written as a calibrated robot without ``--force`` (exit 2, nothing
written); changes beyond tolerance are flagged in the table, the JSON and the file.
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
    print_ignored,
    table,
)
from wirecal.cli._outputs import check_outputs

POINT_MODELS = ("position", "distance", "distance-all")


def _patterns(values: list[str] | None) -> list[str] | None:
    """``--free a --free b`` or ``--free 'a,b'``: one flat list of globs."""
    if not values:
        return None
    out = [p for v in values for p in re.split(r"[,\s]+", v) if p]
    return out or None


def _floats3(spec: str, option: str) -> tuple[float, float, float]:
    parts = [p for p in re.split(r"[,\s]+", spec.strip()) if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise DataError(f"{option}: expected three numbers x,y,z [mm], got {spec!r}") from None
    if len(values) != 3 or not all(np.isfinite(values)):
        raise DataError(f"{option}: expected three finite numbers x,y,z [mm], got {spec!r}")
    return values[0], values[1], values[2]


def _tolerance_spec(spec: str | None) -> dict[str, float] | None:
    """``'j*.d=2,tool.*=50,angle=0.5'`` -> {pattern: value} (mm, deg, 1 for scale factors)."""
    if spec is None:
        return None
    out: dict[str, float] = {}
    for part in (p.strip() for p in spec.split(",")):
        if not part:
            continue
        key, sep, value = part.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not sep or not key.strip() or not number > 0 or not np.isfinite(number):
            raise DataError(
                f"--tolerance: expected 'pattern=value,…' with values > 0 in mm, deg or 1 "
                f"(e.g. 'j*.d=2,tool.*=50,angle=0.5'), got {part!r}"
            )
        out[key.strip()] = number
    return out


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
        None,
        "--free",
        help="globs of parameters to free (repeat, or 'a,b,…'); default DH, tool.*, frame",
    ),
    fix: list[str] | None = typer.Option(
        None, "--fix", help="globs of parameters to fix (repeat, or 'a,b,…')"
    ),
    base: str = typer.Option(
        "nominal",
        "--base",
        help="nominal: the robot keeps its base, the measurement frame absorbs what trades "
        "with it | measured: the frame stays as given, the robot's base.* is identified",
    ),
    tool: str | None = typer.Option(
        None, "--tool", help="tool (TCP) in the flange frame x,y,z in mm: start value"
    ),
    tcp_only: bool = typer.Option(
        False, "--tcp-only", help="identify only the tool and the frame; the robot stays as given"
    ),
    tolerance: str | None = typer.Option(
        None,
        "--tolerance",
        help="plausible change per parameter, 'glob=value,…' in mm, deg (1 for scale "
        "factors), e.g. 'j*.d=2,tool.*=50'; default 5 mm, 1 deg, 1e-3, or the robot "
        "file's tolerances",
    ),
    force: bool = typer.Option(
        False,
        "--force",
        help="write the calibrated robot even if the fit did not converge or a std exceeds "
        "its tolerance",
    ),
    method: str = typer.Option("trf", "--method", help="trf | lm"),
    loss: str = typer.Option("linear", "--loss", help="linear | soft_l1 | huber | cauchy"),
    repeats: str = typer.Option(
        "average", "--repeats", help="repeated readings of one point id: average | weight"
    ),
    sigma_mm: float | None = typer.Option(
        None,
        "--sigma",
        help="stated measurement noise σ in mm, per coordinate or reading, for the χ² test; "
        "default none (no test)",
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
    json_detail: bool | None = typer.Option(
        None,
        "--json-detail/--no-json-detail",
        help="per-pose residuals and axes in the JSON; default: only up to 2000 poses",
    ),
) -> None:
    """Identify the kinematic errors of ROBOT from DATA; report what the data determine."""
    import json

    from wirecal.identification import BASE_MODES, MODEL_KINDS, build_model, expand_tolerances
    from wirecal.identification import calibrate as identify
    from wirecal.io import (
        atomic_write_many,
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
    if base not in BASE_MODES:
        raise DataError(f"--base: expected one of {', '.join(BASE_MODES)}, got {base!r}")
    if sigma_mm is not None and not (sigma_mm > 0 and np.isfinite(sigma_mm)):
        raise DataError(f"--sigma: expected a noise > 0 mm, got {sigma_mm}")
    if tcp_only and free:
        raise DataError("--tcp-only frees the tool and the frame: give it or --free, not both")
    tool_mm = _floats3(tool, "--tool") if tool is not None else None
    tol_spec = _tolerance_spec(tolerance)
    check_outputs(
        {"-o": output, "--json": json_out},
        {"ROBOT": robot, "DATA": data, "--rig": rig, "--columns": columns},
    )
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
    if tool_mm is not None:
        nominal = nominal.replace(tool=tuple(v * 1e-3 for v in tool_mm))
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
            base=base,
        )
        if free_p is not None:
            _check_patterns(res_model.layout, free_p, "--free")
        if fix_p is not None:
            _check_patterns(res_model.layout, fix_p, "--fix")
        tolerances = None
        if tol_spec is not None:
            try:
                tolerances = expand_tolerances(
                    res_model.layout.names, tol_spec, length_factor=1e-3, angle_factor=np.pi / 180
                )
            except DataError as exc:
                raise DataError(f"--tolerance: {exc}") from None
        result = identify(
            res_model,
            free=free_p,
            fix=fix_p,
            tcp_only=tcp_only,
            tolerances=tolerances,
            method=method,
            loss=loss,
            max_nfev=max_nfev,
        )
        validation = None
        if val.n_rows:
            validation = _validate(model, result, val, measured_points, the_rig)
    except DataError as exc:
        if str(exc).startswith((str(data), "--")):
            raise
        raise DataError(f"{data}: {exc}") from None
    plaus = result.plausibility()
    calibrated = calibrated_robot(result, plaus)
    extra = {"rig": rig_to_dict(the_rig)} if the_rig is not None else None
    data_dict = result_to_dict(
        result,
        dataset_file=str(data),
        validation=validation,
        extra=extra,
        rows=cal.rows,
        detail=json_detail,
        plaus=plaus,
    )
    _print_summary(result, plaus, validation, cal.rows)
    refusal = _refusal(result, plaus)
    if refusal and output is not None and not force:
        # neither file: the JSON alone would pass for a result with a calibrated robot
        raise DataError(f"{data}: calibrated robot not written: {refusal} (--force writes it)")
    # serialise both before writing either, so no error leaves one file without the other
    robot_text = dump_robot(calibrated) if output is not None else None
    json_text = None
    if json_out is not None:
        json_text = json.dumps(data_dict, indent=1, allow_nan=False) + "\n"
    # both files or neither (issue 13.6)
    atomic_write_many(
        {p: t for p, t in ((json_out, json_text), (output, robot_text)) if p is not None}
    )
    for p, what in ((output, "calibrated robot"), (json_out, "result")):
        if p is not None:
            console.print(f"wrote {what}: {p}")
    if refusal:
        console.print(f"warning: {refusal}")


def _refusal(result, plaus) -> str:
    """Why the result must not be used as a calibrated robot ('' when it may)."""
    if not result.success:
        return f"the solver did not converge ({result.message})"
    std = plaus.std_flags
    if std:
        names = ", ".join(f.name for f in std[:4]) + (" …" if len(std) > 4 else "")
        return (
            f"{len(std)} standard deviation(s) exceed their tolerance ({names}): the data "
            "do not determine them; fix them or measure more varied poses"
        )
    # a change beyond tolerance that no frame/tool trade explains (swapped or mirrored
    # columns, wrong robot model, gross errors) must not leave as a calibrated robot
    bad = [f for f in plaus.flags if f.kind == "change" and f.cause != "frame/tool trade"]
    if bad:
        names = ", ".join(f.name for f in bad[:4]) + (" …" if len(bad) > 4 else "")
        return (
            f"{len(bad)} parameter change(s) exceed their tolerance ({names}; cause: "
            f"{bad[0].cause}): check the column mapping, units and robot model"
        )
    return ""


def _check_patterns(layout, patterns: list[str], option: str) -> None:
    try:
        layout.select(patterns)
    except ModelError as exc:
        raise ModelError(
            f"{option}: {exc}; parameters are named like j1.a, j2.beta, tool.z, rig.x, w1.offset"
        ) from None


def _frame(x, layout):
    from wirecal.geometry import transform_from_pose

    return transform_from_pose(np.array([x[layout.index(f"rig.{c}")] for c in _FRAME6]))


_FRAME6 = ("x", "y", "z", "rx", "ry", "rz")


def _validate(kind, result, val, measured_points, rig) -> dict:
    """Errors on the rows marked ``validation``, before and after, registered alike: the
    nominal robot with the frame/instrument fitted to it on the calibration data
    (``result.x_before``), and the calibrated robot with its own."""
    from wirecal.evaluation import validate
    from wirecal.identification import ResidualStats, build_model

    mdl = result.model
    layout = mdl.layout
    robot_before, robot_after = mdl.robot_at(result.x_before), result.robot
    pts = measured_points(val)
    if kind in POINT_MODELS and pts is not None:
        if kind == "position":
            v = validate(
                robot_before,
                robot_after,
                val.q,
                pts,
                measured2base=_frame(result.x, layout),
                measured2base_before=_frame(result.x_before, layout),
            )
            block = v.as_block()
            block["registration"] = result.registration
            block["quantity"] = "position error"
            return block
        v = validate(robot_before, robot_after, val.q, pts)
        block = v.as_block()
        block["registration"] = (
            "distances need no frame; position errors after each robot's best-fit rigid "
            "transform onto the measured points"
        )
        block["quantity"] = "distance error"
        return block
    # wire models: reading residuals at the validation poses with the instrument parameters
    # of each fit
    vm = build_model(kind, mdl.robot, val.q, readings=val.readings, rig=rig)
    sb = ResidualStats.of(vm.residuals(result.x_before), vm.row_pose, vm.n_poses)
    sa = ResidualStats.of(vm.residuals(result.x), vm.row_pose, vm.n_poses)
    block = {
        "registration": result.registration,
        "quantity": "wire reading residual",
        "per_pose_before_m": sb.per_pose_rms,
        "per_pose_after_m": sa.per_pose_rms,
        "stats": {
            "reading_before": {"rms_mm": sb.rms * 1e3, "max_mm": sb.max_abs * 1e3},
            "reading_after": {"rms_mm": sa.rms * 1e3, "max_mm": sa.max_abs * 1e3},
        },
    }
    block.update(_located_tcp_errors(result, val, robot_before, robot_after))
    return _merge_position_stats(block)


def _located_tcp_errors(result, val, robot_before, robot_after) -> dict:
    """TCP position errors at validation poses whose readings locate a point (a rig of 3 or
    more wires, every reading present), each robot with its own registration."""
    from wirecal.evaluation import error_stats
    from wirecal.kinematics import tcp_positions
    from wirecal.measurement import locate

    mdl = result.model
    if not hasattr(mdl, "rig_at") or getattr(mdl.rig, "n_wires", 0) < 3:
        return {}
    ok_rows = np.all(np.isfinite(val.readings), axis=1)
    if ok_rows.sum() == 0:
        return {}
    located = {}
    for key, x in (("before", result.x_before), ("after", result.x)):
        loc = locate(mdl.rig_at(x), val.readings[ok_rows])
        frame = _frame(x, mdl.layout)
        located[key] = (loc.ok, loc.points_in_rig @ frame[:3, :3].T + frame[:3, 3])
    both = located["before"][0] & located["after"][0]
    if not both.any():
        return {}
    q = val.q[ok_rows][both]
    errors = {
        key: np.linalg.norm(located[key][1][both] - tcp_positions(robot, q), axis=1)
        for key, robot in (("before", robot_before), ("after", robot_after))
    }
    return {
        "position_note": (
            f"TCP position errors of {int(both.sum())} of {val.n_rows} validation poses, "
            "located from their readings through each fit's rig"
        ),
        "position_before_m": errors["before"],
        "position_after_m": errors["after"],
        "stats_position": {
            "position_before": error_stats(errors["before"]).as_mm_dict(),
            "position_after": error_stats(errors["after"]).as_mm_dict(),
        },
    }


def _merge_position_stats(block: dict) -> dict:
    block["stats"].update(block.pop("stats_position", {}))
    return block


def _param_rows(result, plaus):
    ident = result.identifiability
    m = result.model
    rows = []
    for k in np.flatnonzero(ident.identifiable):
        name = result.layout.names[k]
        f, unit = (180 / np.pi, "deg") if result.layout.is_angle()[k] else (1e3, "mm")
        if name.endswith(".scale"):
            f, unit = 1.0, "1"
        kinds = {fl.kind for fl in plaus.flagged(name)}
        mark = " ".join(("!change" if "change" in kinds else "", "!std" if "std" in kinds else ""))
        rows.append(
            [
                name,
                unit,
                fmt(m.x0[k] * f),
                fmt(result.x[k] * f),
                fmt(result.std[k] * f, 5),
                fmt(result.tolerances[k] * f, 3) if result.change_checked[k] else "—",
                mark.strip(),
            ]
        )
    return rows


def _print_summary(result, plaus, validation, rows_in_file) -> None:
    ident = result.identifiability
    m = result.model
    console.print(
        f"{m.name} model, {m.n_poses} poses, {m.n_residuals} residuals; "
        f"{ident.rank} identifiable of {int(ident.free.sum())} free parameters "
        f"(condition {ident.condition:.3g}, singular-value gap {ident.gap:.3g})"
    )
    q = result.quantity
    rows = [
        [f"calibration {q} RMS [mm]", fmt(result.before.rms * 1e3), fmt(result.after.rms * 1e3)],
        [
            f"calibration {q} max [mm]",
            fmt(result.before.max_abs * 1e3),
            fmt(result.after.max_abs * 1e3),
        ],
    ]
    if validation is not None:
        stats = validation["stats"]
        for key, label in (
            ("position", "validation position error"),
            ("distance", "validation distance error"),
            ("reading", "validation wire reading residual"),
        ):
            b, a = stats.get(f"{key}_before"), stats.get(f"{key}_after")
            if b is None:
                continue
            for stat in ("mean_mm", "max_mm", "std_mm", "rms_mm"):
                if stat in b:
                    rows.append([f"{label} {stat[:-3]} [mm]", fmt(b[stat]), fmt(a[stat])])
    console.print(f"before / after, registered alike: {result.registration}")
    console.print(table("before / after", ["quantity", "before", "after"], rows))
    console.print(
        table(
            "identified parameters",
            ["name", "unit", "nominal", "identified", "std", "tol", "flag"],
            _param_rows(result, plaus),
            right=2,
        )
    )
    for text in ident.messages():
        console.print(f"  • {text}")
    if result.outlier_poses.size:
        shown = ", ".join(str(rows_in_file[k]) for k in result.outlier_poses)
        console.print(f"outlier poses (left out of the final fit), file lines: {shown}")
    if result.chi2:
        c = result.chi2
        console.print(
            f"χ² = {c['statistic']:.1f} on {c['dof']:.6g} dof (ratio {c['ratio']:.3f}, "
            f"p = {c['p_value']:.3g}) against the stated noise: {c['interpretation']}"
        )
    for f in plaus.flags:
        console.print(f"  ! {f.cause}: {f.text}")
    console.print(f"plausibility: {plaus.summary}")
