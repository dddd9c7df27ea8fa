"""A small real calibration for the report tests: SE4300, 20 calibration poses, exact
points of a robot with a known DH error plus 20 µm noise, 8 validation poses.

SI inside (m, rad); the returned mapping is the ``wirecal-result/1`` JSON (mm, deg).
"""

from __future__ import annotations

import base64
import copy
import functools
from typing import Any

import numpy as np

from wirecal.identification import PositionModel, calibrate
from wirecal.io import load_robot, result_to_dict
from wirecal.kinematics import robot_layout, tcp_positions

NOISE = 20e-6  # [m]

#: A 3-wire rig (S1) 1.8 m in front of the robot, turned 30° about z [mm, deg]; anchors on a
#: circle of radius 300 mm at 0°, 120°, 240° in the rig frame.
RIG = {
    "name": "three-wire",
    "placement": [1800.0, 0.0, -200.0, 0.0, 0.0, 30.0],
    "wires": [
        {"name": "w1", "anchor": [300.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0]},
        {"name": "w2", "anchor": [-150.0, 259.8076211353316, 0.0], "axis": [0.0, 0.0, 1.0]},
        {"name": "w3", "anchor": [-150.0, -259.8076211353316, 0.0], "axis": [0.0, 0.0, 1.0]},
    ],
}


def make_result(seed: int = 7, *, validation: bool = True, rig: bool = True) -> dict[str, Any]:
    """The JSON mapping of a position-model calibration with known truth (a fresh copy:
    the calibration (~2 s of CPU) runs once per process and arguments, the tests edit
    their copy)."""
    return copy.deepcopy(_calibrated(seed, validation, rig))


@functools.cache
def _calibrated(seed: int, validation: bool, rig: bool) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    robot = load_robot("se4300")
    lo = np.array([a.limits[0] for a in robot.axes])
    hi = np.array([a.limits[1] for a in robot.axes])
    q_cal = rng.uniform(0.6 * lo, 0.6 * hi, size=(20, robot.n_axes))
    q_val = rng.uniform(0.6 * lo, 0.6 * hi, size=(8, robot.n_axes))
    names = robot_layout(robot).names
    is_dh = np.array([n.startswith("j") and n.split(".")[1] != "beta" for n in names])
    scale = np.array(
        [np.deg2rad(0.05) if n.split(".")[-1] in ("alpha", "theta") else 0.5e-3 for n in names]
    )
    x_true = (
        robot.parameter_vector() + np.where(is_dh, rng.normal(0.0, 1.0, len(names)), 0.0) * scale
    )
    points = tcp_positions(robot, q_cal, x_true) + rng.normal(0.0, NOISE, (20, 3))
    result = calibrate(PositionModel.build(robot, q_cal, points, sigma=NOISE))
    # without a rig block the points are a tracker's, in its own frame (rig.x … rig.rz);
    # with one they stand for points located by the rig's wires
    extra: dict[str, Any] = {"system": "3-wire rig (position model)" if rig else "tracker"}
    if rig:
        extra["rig"] = RIG
    val = None
    if validation:
        truth = tcp_positions(robot, q_val, x_true)
        before = np.linalg.norm(tcp_positions(robot, q_val) - truth, axis=1)
        # through the identified frame (it carries what trades with the base: j1.d, j1.theta)
        after = np.linalg.norm(result.tcp_in_given_frame(q_val) - truth, axis=1)
        d_true = np.linalg.norm(np.diff(truth, axis=0), axis=1)
        d_before = np.linalg.norm(np.diff(tcp_positions(robot, q_val), axis=0), axis=1) - d_true
        d_after = (
            np.linalg.norm(np.diff(tcp_positions(result.robot, q_val), axis=0), axis=1) - d_true
        )
        val = {
            "per_pose_before_m": before,
            "per_pose_after_m": after,
            "distance_before_m": d_before,
            "distance_after_m": d_after,
            "stats": {"position": {"max_m": before.max(), "mean_m": before.mean()}},
        }
    return result_to_dict(result, dataset_file="sim-tracker.csv", validation=val, extra=extra)


def png_only_figures(monkeypatch) -> None:
    """Embed every figure of the next reports as a small PNG only (10 dpi), for the tests
    whose claim is the page's text (tables, sentences, escaping, alt text = the axis labels):
    each figure is still built and drawn from the data, only the second (SVG) encoding and
    the full-size raster, about half of a report's CPU, are left out. The encoding itself is
    checked at full size by test_report.py's figure test, test_figures.py and
    test_chromium.py."""
    from wirecal.report import _figures

    def small_png(fig, dpi: int = 100) -> str:
        data = _figures._png_bytes(fig, 10)
        return "data:image/png;base64," + base64.b64encode(data).decode("ascii")

    monkeypatch.setattr(_figures, "figure_to_data_uri", small_png)


def flagged_result(change_mm: float = 400.0) -> dict:
    """A result whose j1.d moved by ``change_mm`` with a 5 mm tolerance, flagged in the
    fields of SLICES.md (the tracker's height gone into the robot's first joint)."""
    data = make_result(seed=7)
    for p in data["parameters"]:
        p["tolerance"] = 5.0 if p["unit"] == "mm" else 1.0
        p["exceeds_tolerance"] = False
        if p["name"] == "j1.d":
            p["value"] = p["nominal"] + change_mm
            p["error"] = change_mm
            p["std"] = 38.5
            p["exceeds_tolerance"] = True
            p["std_exceeds_tolerance"] = True
    data["plausibility"] = {
        "ok": False,
        "summary": "1 parameter changed by more than its tolerance: j1.d by 400 mm",
        "flags": [
            {
                "name": "j1.d",
                "unit": "mm",
                "change": change_mm,
                "tolerance": 5.0,
                "std": 38.5,
                "cause": "frame/tool trade",
                "text": "j1.d trades with rig.z: the tracker height went into the robot",
            }
        ],
    }
    return data
