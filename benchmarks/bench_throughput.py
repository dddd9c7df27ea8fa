"""Row 5 — sensitivity map and locate throughput.

* the paper's sensitivity analysis (S7): ``sensitivity_coefficient`` of the 1D wire over the
  10 701 configurations × 10 Monte-Carlo samples, and, where the planning layer has it, the
  whole ``sensitivity_map`` (FK of the grid, coefficients, map coordinates);
* ``locate`` (batched Levenberg–Marquardt from the closed-form start) for the paper's 3-wire
  rig, points per second, with the located points checked against the truth.
No peer library offers either; the rows give absolute throughput only.
"""

from __future__ import annotations

import numpy as np
from _common import Section, fmt_rate, fmt_sci, measure

import wirecal.planning as planning
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.measurement import locate, rig_1d, rig_readings
from wirecal.simulation import paper_rigs, random_poses

N_PAPER = 10_701


def _paper_configurations(robot) -> np.ndarray:
    if hasattr(planning, "section_grid"):
        return planning.section_grid(robot)
    return random_poses(robot, N_PAPER, np.random.default_rng(5))


def run(quick: bool) -> Section:
    sec = Section(
        "throughput",
        "5. Sensitivity map and locate throughput",
        ["task", "items", "time", "throughput", "check"],
    )
    robot = load_robot("se4300")
    q = _paper_configurations(robot)
    if hasattr(planning, "paper_sensitivity_rig"):
        rig = planning.paper_sensitivity_rig()
    else:
        rig = rig_1d((2.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0), radius=0.015)
    pts = rig.to_rig(tcp_positions(robot, q))
    wire = rig.wires[0]
    # sensitivity_coefficient refuses targets inside the pulley; the map marks them NaN
    near = np.linalg.norm(pts - np.asarray(wire.anchor), axis=1) <= 0.1
    pts = pts[~near]
    if near.any():
        sec.notes.append(
            f"sensitivity_coefficient: {int(near.sum())} of {near.size:,} grid targets lie "
            "within 0.1 m of the pulley and are left out (it refuses targets inside the "
            "pulley; sensitivity_map marks them NaN)."
        )
    t = measure(
        lambda: planning.sensitivity_coefficient(
            wire, pts, n_samples=10, rng=np.random.default_rng(0)
        )
    )
    s = planning.sensitivity_coefficient(wire, pts, n_samples=10, rng=np.random.default_rng(0))
    sec.add(
        "sensitivity_coefficient (1D wire, 10 samples)",
        f"{pts.shape[0]:,} × 10",
        str(t),
        fmt_rate(pts.shape[0] / t.median) + " configs",
        f"{int(np.sum(np.isfinite(s))):,} finite",
    )
    if hasattr(planning, "sensitivity_map"):
        t = measure(lambda: planning.sensitivity_map(robot, rig, rng=np.random.default_rng(0)))
        m = planning.sensitivity_map(robot, rig, rng=np.random.default_rng(0))
        sec.add(
            "sensitivity_map (paper grid, FK + map coords)",
            f"{m.n:,} × {m.n_samples}",
            str(t),
            fmt_rate(m.n / t.median) + " configs",
            f"{int(np.sum(np.isfinite(m.coefficient))):,} finite",
        )
    else:
        sec.notes.append("wirecal.planning has no sensitivity_map yet: that row is skipped.")

    rig3 = paper_rigs()["paper-3wire"]
    rng = np.random.default_rng(6)
    for n in (1_000, 10_000) if quick else (1_000, 100_000):
        in_rig = np.column_stack(
            [rng.uniform(-0.8, 0.8, n), rng.uniform(-0.8, 0.8, n), rng.uniform(0.3, 1.5, n)]
        )
        truth = rig3.to_base(in_rig)
        readings = rig_readings(rig3, truth)
        t = measure(lambda readings=readings: locate(rig3, readings))
        res = locate(rig3, readings)
        err = float(np.nanmax(np.linalg.norm(res.points - truth, axis=1)))
        ok = int(np.sum(res.ok))
        sec.add(
            "locate (3-wire rig, r = 15 mm, noise-free)",
            f"{n:,}",
            str(t),
            fmt_rate(n / t.median) + " points",
            f"{ok:,}/{n:,} ok, max error {fmt_sci(err, 'm')}",
        )
        sec.check(
            f"locate recovers {n:,} points within 1e-9 m (max {fmt_sci(err, 'm')})",
            ok == n and err < 1e-9,
        )
    sec.notes.append(
        "time per call for all items (median of 5 repeats); "
        "no peer offers wire-rig sensitivity or locate."
    )
    return sec
