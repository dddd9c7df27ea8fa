"""``wirecal demo``: the paper's simulated calibration of the SE4300, end to end.

Simulates the three measurement systems of Luo et al. (2017) on the built-in files, writes
the measurement CSVs in the standard format, identifies each system through its model(s),
prints the analogue of the paper's Table 1 and writes calibrated robots, JSON results, the
Table 1/2 analogues and a self-contained ``report.html``. Same seed, same bytes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import console, dataset_of, fmt, table


def outcome_json(outcome, rig, csv_name: str) -> dict:
    """The wirecal-result mapping of one scenario outcome, validated against the truth."""
    from wirecal.io import result_to_dict, rig_to_dict

    stats = {k: v.as_mm_dict() for k, v in outcome.stats().items()}
    validation = {
        "reference": "true robot (simulation), noise-free, validation poses",
        "registration": "best-fit rigid" if outcome.registered else "base frame",
        "per_pose_before_m": outcome.position_before,
        "per_pose_after_m": outcome.position_after,
        "per_pose_after_registered_m": outcome.position_after_registered,
        "distance_before_m": outcome.distance_before,
        "distance_after_m": outcome.distance_after,
        "predicted_rms_m": outcome.predicted_rms,
        "predicted_rms_registered_m": outcome.predicted_rms_registered,
        "stats": stats,
    }
    return result_to_dict(
        outcome.result,
        dataset_file=csv_name,
        validation=validation,
        extra={"rig": rig_to_dict(rig), "system": outcome.system},
    )


def table2_markdown(rows: list[dict], systems: list[str]) -> str:
    head = "| parameter | unit | nominal | true | " + " | ".join(systems) + " |\n"
    head += "|---" * (4 + len(systems)) + "|\n"
    lines = []
    for r in rows:
        cells = [r["parameter"], r["unit"], f"{r['nominal']:.3f}", f"{r['true']:.3f}"]
        for s in systems:
            v = r[s]
            mark = "" if v["status"] == "identified" else " (fixed)"
            cells.append(f"{v['value']:.3f}{mark}")
        lines.append("| " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


TABLE1_COLUMNS = [
    ("system", "system"),
    ("model", "model"),
    ("distance_max_mm", "d max"),
    ("distance_mean_mm", "d mean"),
    ("distance_std_mm", "d std"),
    ("position_max_mm", "p max"),
    ("position_mean_mm", "p mean"),
    ("position_std_mm", "p std"),
    ("registered_rms_mm", "reg RMS"),
    ("registered_predicted_rms_mm", "pred"),
]


@app.command()
def demo(
    output: Path = typer.Option(Path("wirecal-demo"), "-o", "--output", help="output folder"),
    seed: int = typer.Option(0, "--seed", help="random seed of the scenario and the noise"),
    sigma_mm: float = typer.Option(0.05, "--sigma", help="wire reading noise σ [mm]"),
    repeatability_mm: float = typer.Option(
        1.0, "--repeatability", help="robot repeatability sphere radius [mm]"
    ),
    repeats: int = typer.Option(5, "--repeats", help="readings averaged per point"),
    no_report: bool = typer.Option(False, "--no-report", help="skip report.html"),
) -> None:
    """Run the paper's simulated calibration (S8) of the SE4300 palletizer end to end."""
    from wirecal.io import (
        atomic_write_text,
        calibrated_robot,
        load_rig,
        load_robot,
        save_result_json,
        save_rig,
        save_robot,
        write_measurements,
    )
    from wirecal.measurement import WireNoise
    from wirecal.simulation import (
        DEMO_SYSTEMS,
        paper_scenario,
        run_system,
        simulate_system,
        table1_rows,
        table2_rows,
    )

    if sigma_mm < 0 or repeatability_mm < 0 or repeats < 1:
        raise DataError("--sigma and --repeatability must be >= 0, --repeats >= 1")
    output.mkdir(parents=True, exist_ok=True)
    nominal = load_robot("se4300")
    # the built-in rig files, as a user would load them
    rigs = {name: load_rig(name) for name in ("paper-1d", "paper-multiplexed", "paper-3wire")}
    scn = paper_scenario(
        nominal,
        seed=seed,
        noise=WireNoise(sigma=sigma_mm * 1e-3),
        repeatability=repeatability_mm * 1e-3,
        repeats=repeats,
        rigs=rigs,
    )
    rng = np.random.default_rng(seed + 1)
    save_robot(scn.truth.replace(name="se4300-true"), output / "truth.yaml")
    data_by_rig = {}
    outcomes, results = [], []
    for system, rig_name, model in DEMO_SYSTEMS:
        rig = scn.rigs[rig_name]
        if rig_name not in data_by_rig:
            data_by_rig[rig_name] = simulate_system(scn, rig_name, rng)
            write_measurements(
                output / f"data-{rig_name}.csv", dataset_of(data_by_rig[rig_name], nominal), nominal
            )
            save_rig(rig, output / f"rig-{rig_name}.yaml")
        o = run_system(scn, system, rig_name, model, rng, data=data_by_rig[rig_name])
        outcomes.append(o)
        stem = f"{rig_name}-{model}"
        save_robot(calibrated_robot(o.result), output / f"calibrated-{stem}.yaml")
        res = outcome_json(o, rig, f"data-{rig_name}.csv")
        save_result_json(output / f"result-{stem}.json", res)
        results.append(res)
    rows1 = table1_rows(outcomes)
    rows2 = table2_rows(scn, outcomes)
    labels = [f"{o.system} / {o.model}" for o in outcomes]
    atomic_write_text(output / "table1.json", json.dumps(rows1, indent=1) + "\n")
    atomic_write_text(output / "table2.md", table2_markdown(rows2, labels))
    if not no_report:
        from wirecal.report import write_report

        summary = [{label: r.get(key) for key, label in TABLE1_COLUMNS} for r in rows1]
        write_report(
            output / "report.html",
            results,
            title="wirecal demo: simulated calibration of the SE4300 (Luo et al. 2017)",
            summary_table=summary,
        )
    console.print(
        f"SE4300, paper Table 2 errors as the truth; {scn.n_cal} calibration + "
        f"{scn.q_val.shape[0]} validation poses; wire noise σ = {sigma_mm} mm, repeatability "
        f"sphere {repeatability_mm} mm, {repeats} readings averaged; seed {seed}"
    )
    console.print(
        table(
            "Table 1 analogue: validation errors against the true robot [mm]",
            [label for _, label in TABLE1_COLUMNS],
            [
                [
                    fmt(r.get(k), 2) if k not in ("system", "model") else str(r[k])
                    for k, _ in TABLE1_COLUMNS
                ]
                for r in rows1
            ],
            right=2,
        )
    )
    console.print(
        "d = distance error between consecutive validation points; p = position error in "
        "the base frame (distance models: after the best-fit rigid transform, all they can "
        "see); reg RMS = position RMS after the best-fit rigid transform for every model; "
        "pred = its prediction from the identified covariance."
    )
    for o in outcomes:
        msgs = o.result.identifiability.messages()
        console.print(
            f"{o.system} / {o.model}: {o.result.identifiability.rank} identifiable; "
            + "; ".join(m for m in msgs if "j4.a" in m)
        )
    console.print(
        f"wrote {output}/ (CSVs, calibrated robots, results, table1.json, table2.md"
        + ("" if no_report else ", report.html")
        + ")"
    )
