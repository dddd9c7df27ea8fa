"""``wirecal study``: the paper's scenario over many seeds, achieved vs predicted error."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import console, fmt, out_path, table


@app.command()
def study(
    seeds: int = typer.Option(50, "--seeds", help="number of noise seeds"),
    first_seed: int = typer.Option(1000, "--first-seed", help="first noise seed"),
    scenario_seed: int = typer.Option(0, "--scenario-seed", help="seed of poses and scenario"),
    sigma_mm: float = typer.Option(0.05, "--sigma", help="wire reading noise σ [mm]"),
    repeatability_mm: float = typer.Option(1.0, "--repeatability", help="sphere radius [mm]"),
    repeats: int = typer.Option(5, "--repeats", help="readings averaged per point"),
    unweighted: bool = typer.Option(
        False, "--unweighted", help="the paper's unweighted sums of squares (no GLS)"
    ),
    json_out: Path | None = typer.Option(None, "--json", help="write the summary as JSON"),
) -> None:
    """Repeat the paper's simulated calibration over SEEDS noise draws; compare the validation
    error reached with the error predicted from the identified covariance."""
    from rich.progress import Progress

    from wirecal.io import atomic_write_text, load_rig, load_robot
    from wirecal.measurement import WireNoise
    from wirecal.simulation import paper_scenario
    from wirecal.simulation import study as run_study

    if seeds < 2:
        raise DataError(f"--seeds: expected at least 2, got {seeds}")
    if sigma_mm < 0 or repeatability_mm < 0 or repeats < 1:
        raise DataError("--sigma and --repeatability must be >= 0, --repeats >= 1")
    out_path(json_out, "--json")
    rigs = {name: load_rig(name) for name in ("paper-1d", "paper-multiplexed", "paper-3wire")}
    scn = paper_scenario(
        load_robot("se4300"),
        seed=scenario_seed,
        noise=WireNoise(sigma=sigma_mm * 1e-3),
        repeatability=repeatability_mm * 1e-3,
        repeats=repeats,
        rigs=rigs,
    )
    scn = replace(scn, weighted=not unweighted)
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("seeds", total=seeds)
        rows = run_study(
            scn,
            range(first_seed, first_seed + seeds),
            progress=lambda k: bar.update(task, completed=k),
        )
    summary = [r.summary() for r in rows]
    console.print(
        table(
            f"validation RMS position error over {seeds} seeds [mm] (registered: after the "
            "best-fit rigid transform)",
            [
                "system",
                "model",
                "reg mean",
                "reg std",
                "reg pred",
                "ratio",
                "base mean",
                "base pred",
                "ratio",
            ],
            [
                [
                    s["system"],
                    s["model"],
                    fmt(s["registered_achieved_mean_mm"], 3),
                    fmt(s["registered_achieved_std_mm"], 3),
                    fmt(s["registered_predicted_mm"], 3),
                    fmt(s["registered_ratio"], 2),
                    fmt(s["achieved_mean_mm"], 3),
                    fmt(s["predicted_mm"], 3),
                    fmt(s["ratio"], 2),
                ]
                for s in summary
            ],
            right=2,
        )
    )
    console.print(
        "ratio = RMS over seeds of the achieved error / RMS of the predicted error "
        "(1 = the estimator reaches its statistical limit)"
    )
    if json_out is not None:
        atomic_write_text(json_out, json.dumps(summary, indent=1) + "\n")
        console.print(f"wrote {json_out}")
