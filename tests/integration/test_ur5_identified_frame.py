"""Real UR5 data: a calibration with the tracker frame free records the identified frame in
the calibrated robot file, and ``wirecal evaluate --registration identified`` validates the
20 random poses with it (the same numbers as mapping the points by the frame by hand)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.geometry import transform_from_pose
from wirecal.io import load_column_mapping, load_robot, read_measurements
from wirecal.kinematics import tcp_positions

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ur5-laser-tracker"
GRID = EXAMPLE / "3D_UR5_uncalibrated_grid_cleaned.csv"
RANDOM = EXAMPLE / "3D_UR5_uncalibrated_random_cleaned.csv"
# the source files with the example's column mappings (they declare no units)
UNITS = ["--length-unit", "mm", "--angle-unit", "deg"]
GRID_ARGS = ["--columns", str(EXAMPLE / "columns-grid.yaml"), *UNITS]
RANDOM_ARGS = ["--columns", str(EXAMPLE / "columns.yaml"), *UNITS]


def test_identified_frame_validates_the_random_poses(tmp_path, capsys):
    cal, res = tmp_path / "cal.yaml", tmp_path / "res.json"
    robot = str(EXAMPLE / "robot.yaml")
    assert (
        main(
            [
                "calibrate",
                robot,
                str(GRID),
                *GRID_ARGS,
                "--model",
                "position",
                "-o",
                str(cal),
                "--json",
                str(res),
            ]
        )
        == 0
    )
    out = tmp_path / "eval.json"
    assert (
        main(
            [
                "evaluate",
                robot,
                str(RANDOM),
                *RANDOM_ARGS,
                "--robot-after",
                str(cal),
                "--registration",
                "identified",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    after = json.loads(out.read_text())["validation"]["per_pose_after_mm"]
    # by hand: the frame from the result JSON, the points mapped, the calibrated FK
    p = {d["name"]: d["value"] for d in json.loads(res.read_text())["parameters"]}
    pose = [
        p[f"rig.{k}"] * (1e-3 if k in "xyz" else np.pi / 180)
        for k in ("x", "y", "z", "rx", "ry", "rz")
    ]
    t = transform_from_pose(pose)
    ds = read_measurements(
        RANDOM,
        load_robot(robot),
        columns=load_column_mapping(EXAMPLE / "columns.yaml"),
        length_unit="mm",
        angle_unit="deg",
    )
    by_hand = np.linalg.norm(
        tcp_positions(load_robot(cal), ds.q) - (ds.points @ t[:3, :3].T + t[:3, 3]), axis=1
    )
    np.testing.assert_allclose(after, by_hand * 1e3, rtol=0, atol=1e-9)  # [mm]
    assert np.mean(after) < 0.2  # 2.57 mm before calibration (docs/real-data-ur5.md)


def test_identified_registration_needs_a_calibrated_frame(capsys):
    robot = str(EXAMPLE / "robot.yaml")
    code = main(
        [
            "evaluate",
            robot,
            str(RANDOM),
            *RANDOM_ARGS,
            "--robot-after",
            robot,
            "--registration",
            "identified",
        ]
    )
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no identified frame" in err


@pytest.mark.parametrize("missing", [["--registration", "identified"]])
def test_identified_registration_without_a_calibrated_robot_is_refused(capsys, missing):
    code = main(["evaluate", str(EXAMPLE / "robot.yaml"), str(RANDOM), *RANDOM_ARGS, *missing])
    assert code == 2
    assert "--robot-after" in capsys.readouterr().err
