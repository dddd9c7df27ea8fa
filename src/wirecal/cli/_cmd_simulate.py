"""``wirecal simulate``: a virtual measurement campaign written as real data would be.

The output CSV has the standard format (axes in deg, readings or points in mm, ``point``
ids of repeated readings, ``split``), so ``wirecal calibrate``/``locate``/``evaluate`` run
on it exactly as on measured files; the truth goes to its own YAML file(s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import LIMITS_HELP, console, dataset_of, out_path


def parse_errors(spec: str) -> tuple[float, float]:
    """``length=0.5,angle=0.05`` (σ in mm and deg) -> (σ_length [m], σ_angle [rad])."""
    values = {"length": None, "angle": None}
    for part in spec.split(","):
        key, sep, value = part.partition("=")
        key = key.strip()
        if not sep or key not in values:
            raise DataError(
                f"--errors: expected 'length=<mm>,angle=<deg>' (σ per parameter kind), got {spec!r}"
            )
        try:
            values[key] = float(value)
        except ValueError:
            raise DataError(f"--errors: {key}: expected a number, got {value!r}") from None
        if not values[key] >= 0:
            raise DataError(f"--errors: {key}: expected σ >= 0, got {value}")
    return (values["length"] or 0.0) * 1e-3, np.deg2rad(values["angle"] or 0.0)


def parse_pose6(spec: str, option: str) -> tuple[float, ...]:
    """``x,y,z,rx,ry,rz`` in mm and deg -> SI 6-vector."""
    try:
        v = [float(x) for x in spec.split(",")]
    except ValueError:
        raise DataError(
            f"{option}: expected 6 numbers x,y,z,rx,ry,rz (mm, deg), got {spec!r}"
        ) from None
    if len(v) != 6:
        raise DataError(f"{option}: expected 6 numbers x,y,z,rx,ry,rz (mm, deg), got {len(v)}")
    return (*(x * 1e-3 for x in v[:3]), *np.deg2rad(v[3:]))


@app.command()
def simulate(
    robot: str = typer.Option("se4300", "--robot", help="nominal robot (file or built-in)"),
    rig: str | None = typer.Option(None, "--rig", help="wire rig (file or built-in)"),
    tracker: bool = typer.Option(False, "--tracker", help="simulate a laser tracker instead"),
    tracker_pose: str = typer.Option(
        "0,0,0,0,0,0", "--tracker-pose", help="tracker2base x,y,z,rx,ry,rz [mm, deg]"
    ),
    tracker_sigma_mm: float = typer.Option(0.015, "--tracker-sigma", help="tracker σ [mm]"),
    truth: Path | None = typer.Option(None, "--truth", help="true robot YAML"),
    errors: str | None = typer.Option(
        None,
        "--errors",
        help="draw the true robot: 'length=<σ mm>,angle=<σ deg>' on every DH parameter, "
        "or 'paper' (the SE4300 of the paper's Table 2); default length=0.5,angle=0.05",
    ),
    poses: Path | None = typer.Option(
        None, "--poses", help="CSV of axis values (units declared in the file)"
    ),
    allow_out_of_limits: bool = typer.Option(False, "--allow-out-of-limits", help=LIMITS_HELP),
    n: int = typer.Option(50, "-n", help="random calibration poses (without --poses)"),
    n_validation: int = typer.Option(0, "--validation", help="random validation poses"),
    sigma_mm: float = typer.Option(0.05, "--sigma", help="Gaussian reading noise σ [mm]"),
    linearity_mm: float = typer.Option(0.0, "--linearity", help="uniform ±a error [mm]"),
    resolution_mm: float = typer.Option(0.0, "--resolution", help="quantisation step [mm]"),
    repeatability_mm: float = typer.Option(
        0.0, "--repeatability", help="robot repeatability sphere radius [mm]"
    ),
    repeats: int = typer.Option(1, "--repeats", help="readings per pose (rows per point id)"),
    offset_error_mm: float = typer.Option(0.0, "--offset-error", help="σ of wire offsets [mm]"),
    scale_error: float = typer.Option(0.0, "--scale-error", help="σ of relative scale errors"),
    seed: int = typer.Option(0, "--seed", help="random seed"),
    output: Path = typer.Option(..., "-o", "--output", help="measurement CSV to write"),
    truth_out: Path | None = typer.Option(None, "--truth-out", help="true robot YAML to write"),
    rig_truth_out: Path | None = typer.Option(
        None, "--rig-truth-out", help="true rig YAML to write (with its offset/scale errors)"
    ),
) -> None:
    """Simulate a calibration campaign: true robot + instrument + noise -> DATA.csv."""
    from wirecal.io import (
        load_rig,
        load_robot,
        read_axes,
        save_rig,
        save_robot,
        write_measurements,
    )
    from wirecal.measurement import WireNoise, draw_rig_errors
    from wirecal.planning import candidate_poses
    from wirecal.simulation import (
        draw_errors,
        paper_true_se4300,
        robot_with_errors,
        simulate_tracker_data,
        simulate_wire_data,
    )

    for p, opt in ((output, "-o"), (truth_out, "--truth-out"), (rig_truth_out, "--rig-truth-out")):
        out_path(p, opt)
    if (rig is None) == (not tracker):
        raise DataError("give exactly one instrument: --rig RIG or --tracker")
    if truth is not None and errors is not None:
        raise DataError("--truth and --errors exclude each other")
    if n < 1 or n_validation < 0 or repeats < 1:
        raise DataError("-n must be >= 1, --validation >= 0 and --repeats >= 1")
    for value, opt in (
        (sigma_mm, "--sigma"),
        (linearity_mm, "--linearity"),
        (resolution_mm, "--resolution"),
        (repeatability_mm, "--repeatability"),
        (offset_error_mm, "--offset-error"),
        (scale_error, "--scale-error"),
        (tracker_sigma_mm, "--tracker-sigma"),
    ):
        if not value >= 0:
            raise DataError(f"{opt}: expected a value >= 0, got {value}")
    rng = np.random.default_rng(seed)
    nominal = load_robot(robot)
    the_rig = load_rig(rig) if rig else None

    if truth is not None:
        true_robot = load_robot(truth)
        if true_robot.n_axes != nominal.n_axes:
            raise DataError(f"{truth}: the true robot must have the axes of {nominal.name!r}")
    elif errors == "paper":
        if nominal.name != "se4300":
            raise DataError("--errors paper applies to the se4300 only")
        true_robot = paper_true_se4300(nominal)
    else:
        s_len, s_ang = parse_errors(errors or "length=0.5,angle=0.05")
        true_robot = robot_with_errors(nominal, draw_errors(nominal, s_len, s_ang, rng))

    true_rig = the_rig
    if the_rig is not None and (offset_error_mm or scale_error):
        true_rig = draw_rig_errors(
            the_rig, offset_sigma=offset_error_mm * 1e-3, scale_sigma=scale_error, rng=rng
        )
    if poses is not None:
        ds = read_axes(poses, nominal, allow_out_of_limits=allow_out_of_limits)
        q_cal = ds.q[ds.split != "validation"]
        q_val = ds.q[ds.split == "validation"]
    else:
        q_cal = candidate_poses(nominal, true_rig, n, rng).q
        q_val = candidate_poses(nominal, true_rig, n_validation, rng).q if n_validation else None

    if true_rig is not None:
        noise = WireNoise(
            sigma=sigma_mm * 1e-3, linearity=linearity_mm * 1e-3, resolution=resolution_mm * 1e-3
        )
        data = simulate_wire_data(
            true_robot,
            true_rig,
            q_cal,
            q_val,
            noise=noise,
            repeatability=repeatability_mm * 1e-3,
            repeats=repeats,
            rng=rng,
        )
    else:
        data = simulate_tracker_data(
            true_robot,
            q_cal,
            q_val,
            tracker2base=parse_pose6(tracker_pose, "--tracker-pose"),
            sigma=tracker_sigma_mm * 1e-3,
            repeatability=repeatability_mm * 1e-3,
            repeats=repeats,
            rng=rng,
        )
    dataset = dataset_of(data, nominal)
    write_measurements(output, dataset, nominal)
    if truth_out is not None:
        save_robot(true_robot.replace(name=f"{nominal.name}-true"), truth_out)
    if rig_truth_out is not None and true_rig is not None:
        save_rig(true_rig, rig_truth_out)
    n_val = 0 if q_val is None else len(q_val)
    what = f"rig {true_rig.name!r} ({true_rig.n_wires} wires)" if true_rig else "laser tracker"
    console.print(
        f"simulated {len(q_cal)} calibration + {n_val} validation poses × {repeats} "
        f"reading(s) with {what}, seed {seed}: wrote {output}"
        + (f", truth {truth_out}" if truth_out else "")
    )
