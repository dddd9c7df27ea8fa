"""Check the paper's own numbers for consistency (docs/paper-reproduction.md).

Builds the SE4300 of Table 3 (nominal), the "simulated error model" of Table 2 (the truth)
and the three identified models of Table 2, and computes — over the scenario's validation
poses and over the whole workspace — the position and distance errors that the paper's
Table 1 reports. Run:  python examples/paper_consistency.py
Units: mm and degrees in the tables below (the paper's), SI inside.
"""

from __future__ import annotations

import numpy as np

from wirecal.evaluation import distance_errors, error_stats, position_errors
from wirecal.geometry import fit_rigid_transform
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.simulation import paper_scenario, random_poses, robot_with_values

# Table 2 columns (mm, deg): a1..a5, d1..d5, alpha1..alpha5, theta1..theta5
TABLE2 = {
    "true (simulated error model)": (
        [392, 1218, 1303, 220, 0],
        [0, 0, 0, 0, -158],
        [-90, 0, 0, 90, 0],
        [0, -90, 138, -48, 0],
    ),
    "1D identified": (
        [393.3, 1218.5, 1303.2, 221.7, -1.3],
        [0.8, 0, 0, 0, -155.1],
        [-90, 0, 0, 89.9, 0.1],
        [0, -90, 137.3, -47.3, 0.2],
    ),
    "multiplexed identified": (
        [388.6, 1218, 1303, 223.8, -0.5],
        [0.6, -0.9, -0.9, -0.8, -158.7],
        [-90, 0, 0, 91.2, 0],
        [0, -90, 138.1, -48, 0],
    ),
    "3-wire identified": (
        [388.5, 1218, 1303, 223.5, 0],
        [1, 0.1, 0.1, 0.1, -159],
        [-90, 0, 0, 89.9, 0],
        [0, -90, 138, -48, 0.1],
    ),
}
# Table 1 of the paper: (distance max, position max, distance mean, position mean,
# distance std, position std) [mm]
TABLE1 = {
    "before": (72.80, 73.13, 16.33, 69.88, 18.66, 1.89),
    "1D identified": (3.81, 6.48, 0.98, 6.16, 0.90, 0.33),
    "multiplexed identified": (1.33, 0.94, 0.37, 0.68, 0.32, 0.21),
    "3-wire identified": (0.02, 0.02, 0.005, 0.01, 0.004, 0.003),
}


def table2_robot(nominal, columns):
    a, d, alpha, theta = columns
    values = {}
    for i in range(5):
        values[f"j{i + 1}.a"] = a[i] * 1e-3
        values[f"j{i + 1}.d"] = d[i] * 1e-3
        values[f"j{i + 1}.alpha"] = np.deg2rad(alpha[i])
        values[f"j{i + 1}.theta"] = np.deg2rad(theta[i])
    return robot_with_values(nominal, values)


def stats_row(model, truth, q, register):
    p_model, p_true = tcp_positions(model, q), tcp_positions(truth, q)
    pos = (
        fit_rigid_transform(p_true, p_model).residuals
        if register
        else position_errors(p_model, p_true)
    )
    dist = np.abs(distance_errors(p_model, p_true))
    s_d, s_p = error_stats(dist), error_stats(pos)
    return [s_d.max, s_p.max, s_d.mean, s_p.mean, s_d.std, s_p.std]


def main() -> None:
    nominal = load_robot("se4300")
    truth = table2_robot(nominal, TABLE2["true (simulated error model)"])
    q_sets = {
        "scenario validation poses (50, |q1| <= 20 deg)": paper_scenario(nominal).q_val,
        "whole workspace (2000 random poses within the limits)": random_poses(
            nominal, 2000, np.random.default_rng(0)
        ),
    }
    head = "d max  p max  d mean  p mean  d std  p std"
    for label, q in q_sets.items():
        print(f"\n{label}   [mm]   ({head})")
        rows = {"before (nominal vs true)": stats_row(nominal, truth, q, register=False)}
        for name in ("1D identified", "multiplexed identified", "3-wire identified"):
            model = table2_robot(nominal, TABLE2[name])
            rows[f"{name}, base frame"] = stats_row(model, truth, q, register=False)
            rows[f"{name}, after best-fit rigid"] = stats_row(model, truth, q, register=True)
        for name, vals in rows.items():
            print(f"  {name:42s}" + "".join(f"{v * 1e3:8.3f}" for v in vals))
    print("\npaper Table 1 [mm]   (" + head + ")")
    for name, vals in TABLE1.items():
        print(f"  {name:42s}" + "".join(f"{v:8.3f}" for v in vals))
    # the combinations the data determine (wirecal's identifiability, docs/identification.md)
    print("\ncombinations j1.a + j4.a and j1.d + j5.d of each Table 2 column [mm]:")
    for name, (a, d, _, _) in TABLE2.items():
        print(f"  {name:32s} a1 + a4 = {a[0] + a[3]:7.1f}   d1 + d5 = {d[0] + d[4]:7.1f}")


if __name__ == "__main__":
    main()
