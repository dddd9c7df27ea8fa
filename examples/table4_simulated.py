"""The paper's Table 4 (GB/T 12642 = ISO 9283 validation) on a simulated SE4300.

Run::

    python examples/table4_simulated.py [--seed 0] [--out DIR]

What it simulates (all choices stated; SI inside, mm at the print):

* true robot: the nominal SE4300 with the paper's Table 2 "simulated error model"
  (:func:`wirecal.simulation.paper_true_se4300`); purely geometric errors;
* robot repeatability: each visit lands uniformly in a sphere of radius 0.5 mm around the
  true pose of the commanded axes (a new draw per visit);
* calibration: the 50 low-sensitivity poses of the paper's scenario (seeded), taught 3
  times each and averaged, measured by

  - a laser tracker (σ = 15 µm per coordinate, the AT901 of the paper) registered to the
    base beforehand, identified with the ``position`` model, tracker frame fixed;
  - the single-wire multiplexed system (S3, the rig ``paper-multiplexed``), readings with
    a ±0.5 mm uniform linearity error (the paper's BCG13 encoder), identified with the
    ``wire`` model (rig placement and wire offsets free, started from the rig file);

* validation, as in the paper: the ISO 9283 cube of the nominal model, its poses P1 … P5;
  the axis values for each pose from the nominal model (before) and from each calibrated
  model (:func:`wirecal.evaluation.compensate`), each run 30 times; the attained positions
  measured by the tracker (σ = 15 µm) in the base frame; position error
  ``|attained − target|`` over the 5 × 30 = 150 measurements: max / mean / std, and the
  ISO 9283 AP_P (worst pose) and RP (worst pose).

With ``--out DIR`` it also writes the robots and the three validation runs as measurement
CSV files (``point`` = pose), so that ``wirecal evaluate`` reproduces each row, e.g.
``wirecal evaluate DIR/tracker.yaml DIR/run_tracker.csv``.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from wirecal.evaluation import (
    compensate,
    cycle_program,
    error_stats,
    iso_cube,
    pose_accuracy,
    pose_repeatability,
)
from wirecal.identification import build_model, calibrate
from wirecal.io import calibrated_robot, load_robot, save_robot, write_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import Dataset, WireNoise, points_in_sphere
from wirecal.simulation import (
    paper_scenario,
    simulate_tracker_data,
    simulate_wire_data,
)

REPEATABILITY = 0.5e-3  # m, radius of the repeatability sphere
TRACKER_SIGMA = 15e-6  # m per coordinate
WIRE_LINEARITY = 0.5e-3  # m, half-width of the uniform reading error
TEACH_REPEATS = 3
N_CYCLES = 30
PAPER_TABLE4_MM = {
    "before (nominal)": (12.52, 5.69, 4.67),
    "after, laser tracker": (4.67, 2.30, 1.79),
    "after, multiplexed wire": (8.26, 4.14, 3.10),
}


def calibrations(seed: int = 0) -> dict:
    """Nominal, truth, and the tracker and wire calibration results of the scenario."""
    nominal = load_robot("se4300")
    scn = paper_scenario(nominal, seed=seed, repeatability=REPEATABILITY, repeats=TEACH_REPEATS)
    rng = np.random.default_rng(seed + 1)
    tracker = simulate_tracker_data(
        scn.truth,
        scn.q_cal,
        sigma=TRACKER_SIGMA,
        repeatability=REPEATABILITY,
        repeats=TEACH_REPEATS,
        rng=rng,
    )
    avg = tracker.averaged()
    q, points = avg.q, avg.points
    pm = build_model("position", nominal, q, points=points)
    tracker_result = calibrate(pm, fix=["rig.*"])  # tracker registered to the base
    rig = scn.rigs["paper-multiplexed"]
    noise = WireNoise(linearity=WIRE_LINEARITY)
    wire = simulate_wire_data(
        scn.truth,
        rig,
        scn.q_cal,
        noise=noise,
        repeatability=REPEATABILITY,
        repeats=TEACH_REPEATS,
        rng=rng,
    )
    avg = wire.averaged()
    q, readings = avg.q, avg.readings
    wm = build_model("wire", nominal, q, readings=readings, rig=rig)
    wire_result = calibrate(wm)
    return {
        "nominal": nominal,
        "truth": scn.truth,
        "tracker": tracker_result,
        "wire": wire_result,
        "rng": rng,
    }


def table4(seed: int = 0, out: Path | None = None) -> dict:
    """Rows of the simulated Table 4 and what went into them (SI units).

    Returns
    -------
    dict with ``rows`` (label → dict of ErrorStats ``stats``, per-pose ``ap_p``, ``rp``,
    per-row ``errors``, axis values ``q``, predicted model error ``predicted`` at P1 … P5
    or None), ``cube``, ``targets``, ``truth``, ``nominal``, ``results``.
    """
    cal = calibrations(seed)
    nominal, truth, rng = cal["nominal"], cal["truth"], cal["rng"]
    cube = iso_cube(nominal, rng=np.random.default_rng(seed + 2))
    targets = cube.positions
    models = {
        "before (nominal)": ("nominal", nominal, None),
        "after, laser tracker": ("tracker", cal["tracker"].robot, cal["tracker"]),
        "after, multiplexed wire": ("wire", cal["wire"].robot, cal["wire"]),
    }
    rows = {}
    for label, (name, model, result) in models.items():
        comp = compensate(nominal, model, targets)
        if not comp.ok.all():
            raise RuntimeError(f"{label}: targets not compensated: {comp.status}")
        run = cycle_program(dataclasses.replace(cube, q=comp.q), N_CYCLES)
        true_tcp = tcp_positions(truth, run.q)
        attained = points_in_sphere(true_tcp, REPEATABILITY, 1, rng)[:, 0]
        measured = attained + TRACKER_SIGMA * rng.normal(size=attained.shape)
        errors = np.linalg.norm(measured - targets[run.pose], axis=1)
        per_pose = measured.reshape(N_CYCLES, len(targets), 3).swapaxes(0, 1)
        rows[label] = {
            "stats": error_stats(errors),
            "ap_p": pose_accuracy(targets, per_pose).ap_p,
            "rp": pose_repeatability(per_pose).rp,
            "errors": errors,
            "q": run.q,
            "pose": run.pose,
            "measured": measured,
            "true_static_error": np.linalg.norm(tcp_positions(truth, comp.q) - targets, axis=1),
            "predicted": None if result is None else result.predicted_tcp_error(comp.q),
        }
        if out is not None:
            if result is not None:
                save_robot(calibrated_robot(result), out / f"{name}.yaml")
            write_measurements(
                out / f"run_{name}.csv",
                Dataset(q=run.q, points=measured, point_ids=run.pose + 1),
                nominal,
            )
    return {
        "rows": rows,
        "cube": cube,
        "targets": targets,
        "truth": truth,
        "nominal": nominal,
        "results": {"tracker": cal["tracker"], "wire": cal["wire"]},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="folder for robots and runs")
    args = parser.parse_args()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    t = table4(args.seed, args.out)
    cube = t["cube"]
    print(
        f"ISO cube: centre {np.round(cube.centre * 1e3, 1).tolist()} mm, edge "
        f"{cube.edge * 1e3:.1f} mm; {N_CYCLES} cycles; repeatability sphere "
        f"{REPEATABILITY * 1e3:g} mm; tracker σ {TRACKER_SIGMA * 1e6:g} µm"
    )
    print()
    print(
        "| | max [mm] | mean [mm] | std [mm] | AP_P worst pose [mm] | RP worst pose [mm] "
        "| static model error at P1–P5, RMS [mm] | predicted, RMS [mm] | paper max/mean/std |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for label, r in t["rows"].items():
        s = r["stats"]
        static = float(np.sqrt(np.mean(r["true_static_error"] ** 2)))
        pred = (
            "—" if r["predicted"] is None else f"{np.sqrt(np.mean(r['predicted'] ** 2)) * 1e3:.3f}"
        )
        paper = "/".join(f"{v:.2f}" for v in PAPER_TABLE4_MM[label])
        print(
            f"| {label} | {s.max * 1e3:.2f} | {s.mean * 1e3:.2f} | {s.std * 1e3:.2f} "
            f"| {r['ap_p'].max() * 1e3:.2f} | {r['rp'].max() * 1e3:.2f} | {static * 1e3:.3f} "
            f"| {pred} | {paper} |"
        )


if __name__ == "__main__":
    main()
