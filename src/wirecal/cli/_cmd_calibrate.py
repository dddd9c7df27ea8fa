"""``wirecal calibrate``: identify a robot from a measurement CSV.

Everything is read, checked and computed before anything is written: a bad file, a bad
option or a data set too small for the identifiable parameters leaves no output behind. A
result that did not converge, or whose standard deviations exceed the parameters'
tolerances, is not written as a calibrated robot without ``--force`` (exit 2, nothing
written); changes beyond tolerance are flagged in the table, the JSON and the file.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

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
    fmt,
    print_ignored,
    table,
)
from wirecal.cli._outputs import check_outputs
from wirecal.kinematics import edge_unit


def _patterns(values: list[str] | None) -> tuple[str, ...] | None:
    """``--free a --free b`` or ``--free 'a,b'``: one flat tuple of globs."""
    if not values:
        return None
    out = tuple(p for v in values for p in re.split(r"[,\s]+", v) if p)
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
    sigma_mm: str | None = typer.Option(
        None,
        "--sigma",
        help="noise σ of one raw measurement in mm: of one wire reading (one value, or one "
        "per wire 'a,b,c' in the rig's order) or of one point coordinate; weights the fit "
        "and states the χ² test's noise; default the rig file's 'noise:' σ, else none",
    ),
    angular_sigma_deg: float | None = typer.Option(
        None,
        "--angular-sigma",
        help="noise σ_θ of one orientation component of a 6-DoF probe reading in deg (model "
        "pose): weights the orientation residuals against the positions; default the pose "
        "system file's angular_sigma; without either the pose fit is refused; more than 10° "
        "is refused (a unit mix-up)",
    ),
    repeatability_mm: float | None = typer.Option(
        None,
        "--repeatability",
        help="robot repeatability: radius in mm of the sphere each visit lands in (variance "
        "ρ²/5 per axis), for the weighting and the χ² test; default 0",
    ),
    weighting: str = typer.Option(
        "auto",
        "--weighting",
        help="auto: generalised least squares when a noise is known (--sigma, the rig file's "
        "noise, --repeatability), with the readings each averaged pose counts (point ids) | "
        "gls: the same, an error without a noise | none: unweighted (the paper's)",
    ),
    max_nfev: int | None = typer.Option(None, "--max-nfev", help="cap on function evaluations"),
    terms: str | None = typer.Option(
        None,
        "--terms",
        help="joint error terms to add: a spec such as 'scale,harmonics:2,compliance', or "
        "'auto' to choose them by 5-fold cross-validation over the calibration poses "
        "(thermal needs a temperature_C column, drift a time_s column, compliance link "
        "masses or a payload)",
    ),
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

    from wirecal.identification import BASE_MODES, MODEL_KINDS, model_kind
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
    from wirecal.pipeline import WEIGHTINGS, CalibrationOptions, OptionError, run_calibration

    if model not in MODEL_KINDS:
        raise DataError(f"--model: expected one of {', '.join(MODEL_KINDS)}, got {model!r}")
    if repeats not in ("average", "weight"):
        raise DataError(f"--repeats: expected 'average' or 'weight', got {repeats!r}")
    if base not in BASE_MODES:
        raise DataError(f"--base: expected one of {', '.join(BASE_MODES)}, got {base!r}")
    if weighting not in WEIGHTINGS:
        raise DataError(f"--weighting: expected one of {', '.join(WEIGHTINGS)}, got {weighting!r}")
    sigma = _sigma_spec(sigma_mm)
    if angular_sigma_deg is not None:
        from wirecal.cli._checks import check_number
        from wirecal.measurement._pose_system import angular_sigma_problem

        check_number(angular_sigma_deg, "--angular-sigma", "deg", inclusive=False)
        problem = angular_sigma_problem(float(np.radians(angular_sigma_deg)))
        if problem is not None:  # the rule of the option and of a system file's angular_sigma
            raise DataError(f"--angular-sigma: {problem}")
    rho_mm = 0.0 if repeatability_mm is None else repeatability_mm
    if not (rho_mm >= 0 and np.isfinite(rho_mm)):
        raise DataError(f"--repeatability: expected a sphere radius >= 0 mm, got {rho_mm}")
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
    if model_kind(model).needs_system and the_rig is None:
        raise DataError(f"{data}: model {model!r} needs wire readings and the rig (--rig)")
    try:
        options = CalibrationOptions(
            model=model,
            free=_patterns(free),
            fix=_patterns(fix),
            base=base,
            tcp_only=tcp_only,
            tool=None
            if tool_mm is None
            else (tool_mm[0] * 1e-3, tool_mm[1] * 1e-3, tool_mm[2] * 1e-3),
            tolerances=tol_spec,
            tolerance_units=("mm", "deg"),
            weighting=weighting,
            sigma=sigma,
            angular_sigma=None if angular_sigma_deg is None else np.radians(angular_sigma_deg),
            repeatability=rho_mm * 1e-3,
            loss=loss,
            method=method,
            max_nfev=max_nfev,
            repeats=repeats,
            terms=terms,
        )
        run = run_calibration(nominal, ds, the_rig, options)
    except OptionError as exc:
        raise DataError(f"{_FLAGS.get(exc.option, exc.option)}: {exc.detail}") from None
    except DataError as exc:
        if str(exc).startswith((str(data), "--")):
            raise
        raise DataError(f"{data}: {exc}") from None
    result, plaus, validation = run.result, run.plausibility, run.validation
    calibrated = calibrated_robot(result, plaus)
    extra: dict[str, Any] = {"rig": rig_to_dict(the_rig)} if the_rig is not None else {}
    extra["weighting"] = run.weighting.description()
    if run.selection is not None:
        extra["term_selection"] = run.selection.to_dict()
        console.print(run.selection.table())
    data_dict = result_to_dict(
        result,
        dataset_file=str(data),
        validation=validation,
        extra=extra,
        rows=run.calibration_rows,
        detail=json_detail,
        plaus=plaus,
    )
    _print_summary(result, plaus, validation, run.calibration_rows)
    console.print(f"weighting: {run.weighting.description()}")
    if "stated_angular_sigma_deg" in data_dict["residuals"]:  # model pose: σ_θ, declared
        r = data_dict["residuals"]
        console.print(f"stated angular noise σ_θ: {r['stated_angular_sigma_deg']:.4g} deg per "
                      f"orientation component ({r['stated_angular_sigma_source']})")  # fmt: skip
    for note in run.notes:
        console.print(f"  note: {note}")
    refusal = run.refusal
    if refusal and output is not None and not force:
        # neither file: the JSON alone would pass for a result with a calibrated robot
        raise DataError(f"{data}: calibrated robot not written: {refusal} (--force writes it)")
    # serialise both before writing either, so no error leaves one file without the other
    robot_text = dump_robot(calibrated) if output is not None else None
    json_text = None
    if json_out is not None:
        json_text = json.dumps(data_dict, indent=1, allow_nan=False) + "\n"
    # both files or neither (issue 13.6)
    files: dict[str | os.PathLike[str], str | bytes] = {}
    if json_out is not None and json_text is not None:
        files[json_out] = json_text
    if output is not None and robot_text is not None:
        files[output] = robot_text
    atomic_write_many(files)
    for p, what in ((output, "calibrated robot"), (json_out, "result")):
        if p is not None:
            console.print(f"wrote {what}: {p}")
    if refusal:
        console.print(f"warning: {refusal}")


#: Fields of CalibrationOptions -> the flag that sets them.
_FLAGS = {
    "free": "--free",
    "fix": "--fix",
    "tolerances": "--tolerance",
    "sigma": "--sigma",
    "angular_sigma": "--angular-sigma",
    "repeatability": "--repeatability",
    "weighting": "--weighting",
    "tool": "--tool",
    "tcp_only": "--tcp-only",
    "max_nfev": "--max-nfev",
    "terms": "--terms",
    "loss": "--loss",
    "method": "--method",
    "model": "--model",
}


def _si3(mm: tuple[float, float, float]) -> tuple[float, float, float]:
    return mm[0] * 1e-3, mm[1] * 1e-3, mm[2] * 1e-3


def _sigma_spec(spec: str | None) -> float | tuple[float, ...] | None:
    """``--sigma 0.05`` or ``--sigma 0.05,0.08,0.05`` (one per wire) [mm] -> m."""
    if spec is None:
        return None
    parts = [p for p in re.split(r"[,\s]+", spec.strip()) if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if not values or not all(v > 0 and np.isfinite(v) for v in values):
        raise DataError(f"--sigma: expected a noise > 0 mm (one, or one per wire), got {spec}")
    return values[0] * 1e-3 if len(values) == 1 else tuple(v * 1e-3 for v in values)


def _param_rows(result, plaus):
    ident = result.identifiability
    m = result.model
    rows = []
    for k in np.flatnonzero(ident.identifiable):
        name = result.layout.names[k]
        unit, f = edge_unit(name)
        extra = 3 if unit == "1" else 0  # a scale of 1e-5 must not print as 0.0000
        kinds = {fl.kind for fl in plaus.flagged(name)}
        mark = " ".join(("!change" if "change" in kinds else "", "!std" if "std" in kinds else ""))
        rows.append(
            [
                name,
                unit,
                fmt(m.x0[k] * f, 4 + extra),
                fmt(result.x[k] * f, 4 + extra),
                fmt(result.std[k] * f, 5 + extra),
                fmt(result.tolerances[k] * f, 3 + extra) if result.change_checked[k] else "—",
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
            ("reading", f"validation {validation.get('quantity', 'reading residual')}"),
        ):
            b, a = stats.get(f"{key}_before"), stats.get(f"{key}_after")
            if b is None:
                continue
            for stat in ("mean_mm", "max_mm", "std_mm", "rms_mm"):
                if stat in b:
                    rows.append([f"{label} {stat[:-3]} [mm]", fmt(b[stat]), fmt(a[stat])])
        ori = validation.get("orientation") or {}  # the pose model: a 6-DoF probe
        for stat in ("mean", "max", "rms") if ori else ():
            b, a = ori["before_deg"][stat], ori["after_deg"][stat]
            rows.append([f"validation orientation error {stat} [deg]", fmt(b, 5), fmt(a, 5)])
    console.print(f"before / after, registered alike: {result.registration}")
    console.print(table("before / after", ["quantity", "before", "after"], rows))
    pairs = result.pair_residuals  # all pairs above 1,000 poses: summarised, not listed
    if pairs is not None and result.residuals.size != pairs.n_pairs and pairs.worst.size:
        (i, j), r = pairs.worst[0], pairs.worst_residual[0]
        console.print(
            f"{pairs.n_pairs:,} pair residuals summarised per pose and by the "
            f"{len(pairs.worst_residual)} worst pairs (result JSON, residuals.worst_pairs); "
            f"worst: file lines {rows_in_file[i]} and {rows_in_file[j]}, {r * 1e3:.4f} mm"
        )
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
        from wirecal.identification import chi2_line

        console.print(f"{chi2_line(c)} against the stated noise: {c['interpretation']}")
    for f in plaus.flags:
        console.print(f"  ! {f.cause}: {f.text}")
    console.print(f"plausibility: {plaus.summary}")
