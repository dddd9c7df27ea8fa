"""``wirecal plan``: choose calibration poses the rig can measure and that identify well."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._checks import check_count, check_number, check_seed
from wirecal.cli._common import console, fmt, table
from wirecal.cli._outputs import check_outputs
from wirecal.cli._systems import require_wire_rig
from wirecal.kinematics import edge_unit

PLAN_CRITERIA = ("O1", "O2", "O3", "O4", "O5", "sensitivity", "random")
DEFAULT_SIGMA_MM = 0.05
#: Most poses chosen, candidates drawn, and validation poses (memory of the design Jacobian).
MAX_POSES = 10_000
MAX_CANDIDATES = 200_000


def _stated_sigma(sigma_mm: float | None, rig) -> float:
    if sigma_mm is not None:
        return check_number(sigma_mm, "--sigma", "mm", inclusive=False) * 1e-3
    if rig is not None and rig.noise is not None:
        s = float(np.mean(rig.noise.sigma_per_wire(rig.n_readings)))
        if s > 0:
            return s
    return DEFAULT_SIGMA_MM * 1e-3


@app.command()
def plan(
    robot: str = typer.Argument(..., help="robot YAML file or built-in name"),
    output: Path = typer.Option(..., "-o", "--output", help="poses CSV to write (axis values)"),
    rig: str | None = typer.Option(None, "--rig", help="rig YAML file or built-in name"),
    model: str | None = typer.Option(
        None,
        "--model",
        "-m",
        help="position | distance | distance-all | point-distance | wire "
        "(default: wire with a rig, position without)",
    ),
    n_poses: int = typer.Option(50, "-n", help="number of calibration poses"),
    criterion: str = typer.Option(
        "O1", "--criterion", help="O1 | O2 | O3 | O4 | O5 | sensitivity (the paper's rule) | random"
    ),
    n_candidates: int = typer.Option(3000, "--candidates", help="candidate poses drawn"),
    n_validation: int = typer.Option(
        500,
        "--validation",
        help="poses of the predicted validation error (drawn like the candidates)",
    ),
    sigma_mm: float | None = typer.Option(
        None, "--sigma", help="stated noise per reading [mm] (default: the rig's, else 0.05)"
    ),
    free: list[str] | None = typer.Option(None, "--free", help="glob of parameters to free"),
    fix: list[str] | None = typer.Option(None, "--fix", help="glob of parameters to fix"),
    seed: int = typer.Option(0, "--seed", help="random seed"),
) -> None:
    """Choose N calibration poses of ROBOT for RIG; write their axis values (deg) to teach."""
    from wirecal.identification import MODEL_KINDS, model_kind
    from wirecal.io import load_rig, load_robot, write_measurements
    from wirecal.measurement import Dataset
    from wirecal.planning import (
        assess_design,
        candidate_poses,
        design_jacobian,
        select_detmax,
        select_low_sensitivity,
        select_random,
    )

    if criterion not in PLAN_CRITERIA:
        raise DataError(
            f"--criterion: expected one of {', '.join(PLAN_CRITERIA)}, got {criterion!r}"
        )
    if model is not None and model not in MODEL_KINDS:
        raise DataError(f"--model: expected one of {', '.join(MODEL_KINDS)}, got {model!r}")
    check_count(n_poses, "-n", 2, MAX_POSES)
    check_count(n_candidates, "--candidates", 1, MAX_CANDIDATES)
    if n_candidates < n_poses:
        raise DataError(f"--candidates: expected >= -n ({n_poses}), got {n_candidates}")
    check_count(n_validation, "--validation", 1, MAX_CANDIDATES)
    check_seed(seed)
    check_outputs({"-o": output}, {"ROBOT": robot, "--rig": rig})
    nominal = load_robot(robot)
    the_rig = load_rig(rig) if rig else None
    kind = model or ("wire" if the_rig is not None else "position")
    if model_kind(kind).needs_system and the_rig is None:
        raise DataError(f"--model {kind} needs a wire rig (--rig)")
    wire_rig = None  # the pulley model of the paper's low-sensitivity rule
    if criterion == "sensitivity":
        if the_rig is None:
            raise DataError("--criterion sensitivity needs a wire rig (--rig)")
        wire_rig = require_wire_rig(the_rig, "plan --criterion sensitivity")
    sigma = _stated_sigma(sigma_mm, the_rig)
    rng = np.random.default_rng(seed)
    cands = candidate_poses(nominal, the_rig, n_candidates, rng)
    val = candidate_poses(nominal, the_rig, n_validation, rng)
    design = design_jacobian(kind, nominal, cands.q, the_rig, free=free or None, fix=fix or None)
    if wire_rig is not None:  # --criterion sensitivity (without a wire rig: refused above)
        index = select_low_sensitivity(cands, wire_rig, n_poses, rng)
    elif criterion == "random":
        index = select_random(cands.n, n_poses, rng)
    else:
        index = select_detmax(design, n_poses, criterion).index
    q_sel = cands.q[index]
    report = assess_design(
        kind,
        nominal,
        q_sel,
        the_rig,
        sigma,
        val.q,
        free=free or None,
        fix=fix or None,
        expected_names=design.model_names,
    )
    ds = Dataset(q=q_sel, axis_names=nominal.axis_names, point_ids=np.arange(1, n_poses + 1))
    write_measurements(output, ds, nominal)
    _print(report, cands, kind, criterion, the_rig, n_poses, output)


def _print(report, cands, kind, criterion, rig, n_poses, output) -> None:
    console.print(
        f"{cands.n} candidate poses ({100 * cands.n / cands.n_drawn:.0f} % of those drawn are "
        f"measurable{' by ' + rig.name if rig is not None else ''}); model {kind}; "
        f"{n_poses} poses chosen by {criterion}"
    )
    idx = report.indices.as_dict()
    console.print(
        table(
            "observability (scaled Jacobian, 1 mm ↔ 1 mrad)",
            list(idx),
            [[f"{v:.4g}" for v in idx.values()]],
            0,
        )
    )
    rows = []
    for name, s in zip(report.names, report.std, strict=True):
        unit, f = edge_unit(name)
        rows.append([name, fmt(s * f, 4), unit])
    console.print(
        table(f"predicted std, σ = {report.sigma * 1e3:.4g} mm", ["parameter", "std", "unit"], rows)
    )
    for msg in report.messages:
        console.print(f"note: {msg}")
    if report.rank_deficient:
        console.print("warning: the chosen poses determine fewer parameters than the candidates")
    console.print(
        f"predicted validation TCP error (RMS over the validation poses): "
        f"{report.predicted_rms * 1e3:.4f} mm"
    )
    console.print(f"poses written to {output} (axis values in deg; mm for prismatic axes)")
