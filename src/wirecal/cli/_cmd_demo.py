"""``wirecal demo``: the paper's simulated calibration of the SE4300, end to end.

Simulates the three measurement systems of Luo et al. (2017) on the built-in files, writes
the measurement CSVs in the standard format, identifies each system through its model(s),
prints the analogue of the paper's Table 1 and writes calibrated robots, JSON results, the
Table 1/2 analogues and a self-contained ``report.html``. Same seed, same bytes.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import typer

from wirecal._errors import DataError
from wirecal.cli._app import app
from wirecal.cli._common import fmt
from wirecal.cli._systems import require_wire_rig


def outcome_json(outcome, rig, csv_name: str) -> dict:
    """The wirecal-result mapping of one scenario outcome, validated against the truth."""
    from wirecal.io import result_to_dict, rig_to_dict

    stats = {k: v.as_mm_dict() for k, v in outcome.stats().items()}
    validation = {
        "reference": "true robot (simulation), noise-free, validation poses",
        "registration": (
            "best-fit rigid transform of each model's TCPs onto the true ones (a distance "
            "model cannot see the base frame)"
            if outcome.registered
            else "none: both models in the true base frame"
        ),
        "quantity": "position error",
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
        extra={
            "rig": rig_to_dict(rig),
            "system": outcome.system,
            "weighting": outcome.run.weighting.description(),
        },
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


#: The report's summary table (the Table 1 analogue): key of table1_rows → column header.
TABLE1_COLUMNS = [
    ("system", "system"),
    ("model", "model"),
    ("distance_max_mm", "d max"),
    ("distance_mean_mm", "d mean"),
    ("distance_std_mm", "d std"),
    ("position_max_mm", "p max"),
    ("position_mean_mm", "p mean"),
    ("position_std_mm", "p std"),
    ("frame", "frame"),
    ("registered_rms_mm", "fit RMS"),
    ("registered_predicted_rms_mm", "fit pred"),
]

FOOTNOTE = (
    "d = distance error between consecutive validation points (frame-free); p = TCP position "
    "error, in the frame of column 'frame': base = the robot's base frame, fit = after the "
    "best-fit rigid transform onto the true TCPs (a distance model cannot see the frame). "
    "fit RMS = position RMS after the best-fit rigid transform for every model (all on one "
    "footing); fit pred = its prediction from the identified covariance."
)


def _frame(row: dict) -> str:
    return "fit" if row.get("registered") else "base"


def _console():
    """The demo's console: the terminal's width, or COLUMNS, else 80 columns when piped
    (the demo's tables are laid out for 80)."""
    import os
    import sys

    from rich.console import Console

    width = None if sys.stdout.isatty() or os.environ.get("COLUMNS", "").isdigit() else 80
    return Console(highlight=False, markup=False, width=width)


def _label(row: dict) -> str:
    return "before (nominal)" if row["system"] == "before" else f"  {row['model']}"


def print_tables(out, rows1: list[dict], outcomes) -> None:
    """Table 1 analogue, the registered RMS against its prediction, and the identifiability
    notes once each, laid out for 80 columns (rows grouped by system)."""
    from rich import box
    from rich.table import Table

    def new(title: str, columns: list[str]) -> Table:
        t = Table(
            title=title,
            title_justify="left",
            header_style="bold",
            box=box.SIMPLE_HEAD,
            padding=(0, 0, 0, 1),
            pad_edge=False,
        )
        for k, c in enumerate(columns):
            t.add_column(c, justify="left" if k == 0 else "right", no_wrap=True)
        return t

    t1 = new(
        "Table 1 analogue: validation errors against the true robot [mm]",
        ["system / model", "d max", "d mean", "d std", "p max", "p mean", "p std", "frame"],
    )
    t2 = new(
        "Position RMS after the best-fit rigid transform [mm]",
        ["system / model", "rank", "fit RMS", "fit pred", "ratio"],
    )
    system = None
    for row, o in zip(rows1, [None, *outcomes], strict=True):
        if o is not None and row["system"] != system:
            system = row["system"]
            t1.add_row(system, *[""] * 7)
            t2.add_row(system, *[""] * 4)
        keys: tuple[str, ...] = ("distance_max_mm", "distance_mean_mm", "distance_std_mm")
        keys += ("position_max_mm", "position_mean_mm", "position_std_mm")
        t1.add_row(_label(row), *(fmt(row.get(k), 2) for k in keys), _frame(row))
        if o is not None:
            fit, pred = row.get("registered_rms_mm"), row.get("registered_predicted_rms_mm")
            ratio = fit / pred if fit is not None and pred else None
            rank = str(o.result.identifiability.rank)
            t2.add_row(_label(row), rank, fmt(fit, 2), fmt(pred, 2), fmt(ratio, 2))
    out.print(t1)
    out.print(FOOTNOTE)
    out.print()
    out.print(t2)
    out.print("ratio = fit RMS / fit pred (≈ 1 when the covariance is right).")
    # the paper's "multiple solutions": each note once, with the systems it applies to
    notes: dict[str, list[str]] = {}
    for o in outcomes:
        for m in o.result.identifiability.messages():
            if "j4.a" in m:
                notes.setdefault(m, []).append(f"{o.system} / {o.model}")
    out.print()
    width = max(out.width, 40)
    for scope in dict.fromkeys(tuple(w) for w in notes.values()):
        label = "every system" if len(scope) == len(outcomes) else "; ".join(scope)
        out.print(f"Identifiability notes ({label}):")
        for m, where in notes.items():
            if tuple(where) == scope:
                text = textwrap.fill(m, width, initial_indent="  • ", subsequent_indent="    ")
                out.print(text)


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
        read_measurements,
        save_result_json,
        save_rig,
        save_robot,
        write_measurements,
    )
    from wirecal.measurement import WireNoise
    from wirecal.simulation import (
        DEMO_SYSTEMS,
        model_rig,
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
    # the paper's built-in wire rigs
    names = ("paper-1d", "paper-multiplexed", "paper-3wire")
    rigs = {name: require_wire_rig(load_rig(name), "demo") for name in names}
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
        csv = output / f"data-{rig_name}.csv"
        if rig_name not in data_by_rig:
            write_measurements(csv, simulate_system(scn, rig_name, rng), nominal)
        # the rig each model identifies with, carrying the sensor noise it was simulated
        # with; the demo identifies from the files it writes, read back as `wirecal
        # calibrate se4300 data-….csv --model … --rig rig-….yaml --repeatability …` reads
        # them, so both give the same numbers (one pipeline)
        kind, model_rig_ = model_rig(scn, rig_name, model)
        rig_file = output / f"rig-{rig_name}{model.removeprefix(kind)}.yaml"
        save_rig(replace(model_rig_, noise=scn.noise), rig_file)
        file_rig = require_wire_rig(load_rig(rig_file), "demo")
        if rig_name not in data_by_rig:
            data_by_rig[rig_name] = read_measurements(csv, nominal, file_rig)
        o = run_system(scn, system, rig_name, model, rng, data=data_by_rig[rig_name], rig=file_rig)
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

        summary = [
            {label: (_frame(r) if key == "frame" else r.get(key)) for key, label in TABLE1_COLUMNS}
            for r in rows1
        ]
        write_report(
            output / "report.html",
            results,
            title="wirecal demo: simulated calibration of the SE4300 (Luo et al. 2017)",
            summary_table=summary,
            summary_note=FOOTNOTE,
        )
    out = _console()
    out.print(
        f"SE4300, paper Table 2 errors as the truth; {scn.n_cal} calibration + "
        f"{scn.q_val.shape[0]} validation poses; wire noise σ = {sigma_mm} mm, repeatability "
        f"sphere {repeatability_mm} mm, {repeats} readings averaged; seed {seed}"
    )
    print_tables(out, rows1, outcomes)
    out.print(
        f"wrote {output}/ (CSVs, calibrated robots, results, table1.json, table2.md"
        + ("" if no_report else ", report.html")
        + ")"
    )
    out.print(
        "the same numbers from the files: wirecal calibrate se4300 "
        f"{output}/data-paper-3wire.csv --model wire --rig {output}/rig-paper-3wire.yaml "
        f"--repeatability {repeatability_mm:g}"
    )
