"""Calibration of the real UR5 (laser tracker, examples/ur5-laser-tracker) through the CLI, as
``docs/real-data-ur5.md`` runs it: straight from the source CSV files with one ``--columns``
mapping, the calibration half of the grid with the ``position`` model, validated on the other
half (``validation=step_order%2``) and on the 20 random poses.

The numbers are the ones the converted files (``ur5_grid.csv``/``ur5_random.csv``, written by
the converter this mapping replaced) gave: ``ur5_reference.json`` was recorded from them
before the converter was removed.

What a user relies on: the calibrated model at least halves the nominal position error on
poses not used for fitting (measured: 2.64 → 0.16 mm on the grid half, 2.57 → 0.15 mm on the
random poses with the frame fixed; 0.105 / 0.100 mm with it free), and the report says
that the residuals stay far above the tracker's noise (χ² ratio ≫ 1). The independent
check of the random poses is numpy on the calibrated YAML, not the command's own numbers.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.geometry import transform_from_pose
from wirecal.io import load_robot, parse_column_mapping, read_measurements
from wirecal.kinematics import tcp_positions

FOLDER = Path(__file__).resolve().parents[2] / "examples" / "ur5-laser-tracker"
ROBOT = FOLDER / "robot.yaml"
GRID = FOLDER / "3D_UR5_uncalibrated_grid_cleaned.csv"
RANDOM = FOLDER / "3D_UR5_uncalibrated_random_cleaned.csv"
REFERENCE = json.loads((Path(__file__).with_name("ur5_reference.json")).read_text())
# the one mapping of docs/real-data-ur5.md (the source files declare no units)
COLUMNS = (
    "q1=joint_1,q2=joint_2,q3=joint_3,q4=joint_4,q5=joint_5,q6=joint_6,"
    "x=x_t-x_dif,y=y_t-y_dif,z=z_t-z_dif,point=step_order"
)
UNITS = ["--length-unit", "mm", "--angle-unit", "deg"]
GRID_ARGS = ["--columns", COLUMNS + ",validation=step_order%2", *UNITS]
RANDOM_ARGS = ["--columns", COLUMNS, *UNITS]
SIGMA_MM = "0.019"  # GTS3800: 15 µm + 6 µm/m at ~0.7 m (docs/real-data-ur5.md)
HAYATI = "j*.a,j*.d,j*.alpha,j*.theta,j2.beta,j3.beta"

VARIANTS = {
    "frame-fixed": ["--fix", "rig.*"],
    "frame-free": [],
    "hayati-frame-fixed": ["--free", HAYATI, "--fix", "rig.*"],
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ur5")
    out = {}
    for name, extra in VARIANTS.items():
        yaml_, json_ = folder / f"{name}.yaml", folder / f"{name}.json"
        args = ["calibrate", str(ROBOT), str(GRID), *GRID_ARGS, "--model", "position"]
        args += ["--sigma", SIGMA_MM]
        code = main([*args, *extra, "-o", str(yaml_), "--json", str(json_)])
        assert code == 0, name
        out[name] = (load_robot(yaml_), json.loads(json_.read_text()), yaml_)
    return out


def _frame(data) -> np.ndarray:
    """rig2base (4, 4) from the result's rig.* values [mm, deg]."""
    p = {x["name"]: x["value"] for x in data["parameters"]}
    pose = np.array([p[f"rig.{k}"] for k in ("x", "y", "z", "rx", "ry", "rz")])
    return transform_from_pose(pose * np.r_[[1e-3] * 3, [np.pi / 180] * 3])


def _random():
    return read_measurements(
        RANDOM,
        load_robot(ROBOT),
        columns=parse_column_mapping(COLUMNS),
        length_unit="mm",
        angle_unit="deg",
    )


def _errors(robot, dataset, frame: np.ndarray | None = None) -> np.ndarray:
    frame = np.eye(4) if frame is None else frame
    in_base = dataset.points @ frame[:3, :3].T + frame[:3, 3]
    return np.linalg.norm(tcp_positions(robot, dataset.q) - in_base, axis=1)  # [m]


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_calibration_at_least_halves_the_error_on_the_validation_half_of_the_grid(runs, variant):
    _, data, _ = runs[variant]
    assert data["success"] and data["n_poses"] == 500
    stats = data["validation"]["stats"]
    before, after = stats["position_before"], stats["position_after"]
    assert stats["position_after"]["n"] == 500
    assert after["mean_mm"] < 0.5 * before["mean_mm"]
    assert after["max_mm"] < 0.5 * before["max_mm"]
    assert after["rms_mm"] < 0.5 * before["rms_mm"]


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_calibration_at_least_halves_the_error_on_the_random_poses(runs, variant):
    robot, data, _ = runs[variant]
    nominal = load_robot(ROBOT)
    rnd = _random()
    # the nominal model against the points as given (registered by the data's authors); the
    # calibrated one through the frame it identified (the identity when fixed)
    before = _errors(nominal, rnd)
    after = _errors(robot, rnd, _frame(data))
    np.testing.assert_allclose(before.mean() * 1e3, 2.570, atol=0.001)  # the README's value
    assert after.mean() < 0.5 * before.mean()
    assert after.max() < 0.5 * before.max()


def test_evaluate_command_agrees_on_the_random_poses_with_the_frame_fixed(runs, tmp_path):
    robot, _, yaml_ = runs["frame-fixed"]
    res = tmp_path / "eval.json"
    args = ["evaluate", str(ROBOT), str(RANDOM), *RANDOM_ARGS, "--robot-after", str(yaml_)]
    assert main([*args, "--registration", "none", "--json", str(res)]) == 0
    stats = json.loads(res.read_text())["validation"]["stats"]["position_after"]
    after = _errors(robot, _random()) * 1e3
    np.testing.assert_allclose(stats["mean_mm"], after.mean(), atol=1e-6)  # [mm]
    np.testing.assert_allclose(stats["max_mm"], after.max(), atol=1e-6)  # [mm]


def test_identifiable_sets_are_the_derived_ones(runs):
    # UR5 standard DH with the SMR 31 mm along z6: the built-in UR5 loses j3.d, j4.d (parallel
    # axes), j5.alpha, j5.theta (a5 = 0, TCP on axis 6) and j6.theta (a6 = 0); j6.alpha moves
    # the offset SMR and is identifiable here: 24 − 5 = 19; a free frame adds x, y, rx, ry
    ranks = {k: v[1]["identifiability"]["rank"] for k, v in runs.items()}
    assert ranks == {"frame-fixed": 19, "frame-free": 23, "hayati-frame-fixed": 21}
    # the tool is free by default and identified as the tool: tool.x, tool.y, tool.z take
    # the place of j6.a, j6.alpha (which moves the offset SMR along y6) and j6.d — same rank
    fixed = {f["name"] for f in runs["frame-fixed"][1]["identifiability"]["fixed"]}
    assert fixed == {"j3.d", "j4.d", "j5.alpha", "j5.theta", "j6.theta", "j6.a", "j6.d", "j6.alpha"}
    texts = [f["text"] for f in runs["frame-fixed"][1]["identifiability"]["fixed"]]
    assert "j3.d is not identifiable on its own: it enters only as j2.d + j3.d" in texts


def test_residuals_stay_well_above_the_tracker_noise(runs):
    # non-geometric errors remain (docs/real-data-ur5.md): the chi-square test says so
    for name, (_, data, _) in runs.items():
        chi2 = data["residuals"]["chi2"]
        assert chi2["ratio"] > 5.0 and chi2["p_value"] < 1e-6, name


def test_hayati_betas_change_the_validation_error_by_little(runs):
    dh = runs["frame-fixed"][1]["validation"]["stats"]["position_after"]["mean_mm"]
    hayati = runs["hayati-frame-fixed"][1]["validation"]["stats"]["position_after"]["mean_mm"]
    assert abs(hayati - dh) < 0.02  # [mm]: 0.160 vs 0.161


@pytest.mark.parametrize("variant", ["frame-fixed", "hayati-frame-fixed"])
def test_the_source_files_give_the_data_of_the_converted_files(runs, variant):
    # issue 13 must-show: the nominal model's errors on the validation half are a function of
    # the data alone (frame fixed: no fit enters them), so they pin the mapped data to the
    # converter's files; the fitted numbers were equal too when recorded, but follow the
    # identification code, which has changed since (ur5_reference.json)
    _, data, _ = runs[variant]
    ref = REFERENCE["calibrate"]["fixed"]
    assert data["n_poses"] == ref["n_poses"] == 500
    for stat in ("mean_mm", "max_mm", "std_mm", "rms_mm"):
        got = data["validation"]["stats"]["position_before"][stat]
        np.testing.assert_allclose(got, ref["validation"]["position_before"][stat], atol=1e-9)


def test_evaluate_on_the_random_source_file_gives_the_numbers_of_the_converted_file(runs, tmp_path):
    _, _, yaml_ = runs["frame-fixed"]
    res = tmp_path / "eval.json"
    args = ["evaluate", str(ROBOT), str(RANDOM), *RANDOM_ARGS, "--robot-after", str(yaml_)]
    assert main([*args, "--registration", "none", "--json", str(res)]) == 0
    stats = json.loads(res.read_text())["validation"]["stats"]
    # the nominal model on the 20 random poses: the data alone (the calibrated model's
    # numbers follow the identification code)
    for stat, value in REFERENCE["evaluate"]["fixed"]["position_before"].items():
        np.testing.assert_allclose(stats["position_before"][stat], value, atol=1e-9)  # mm
