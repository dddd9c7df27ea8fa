"""Issue 15.2 must-shows: the exported URDF's FK (yourdfpy) equals wirecal's to 1e-9 m on 10⁴
poses for the built-ins and calibrated robots with Hayati β and a tool; the calibrated UR5 of
the shared real data, exported and read back by yourdfpy, predicts the validation points with
the same error as wirecal (to 1e-6 mm).

Size: yourdfpy evaluates one pose at a time (~0.9 ms per pose and robot: 10⁴ poses × 6
robots ≈ 55 s CPU). The default run compares 2,000 random poses per robot (the first 2,000
of the same 10⁴, ~12 s); ``WIRECAL_STUDY=full`` compares all 10⁴, the must-show's size. The
criterion is the maximum difference, not a statistic: fewer poses can only miss a rarer bad
configuration, which the full run covers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from study_size import seeds

yourdfpy = pytest.importorskip("yourdfpy")

from wirecal.cli._app import main  # noqa: E402
from wirecal.io import load_robot, parse_column_mapping, read_measurements  # noqa: E402
from wirecal.io._urdf import save_urdf  # noqa: E402
from wirecal.kinematics import mdh_from_dh, tcp_poses, tcp_positions  # noqa: E402
from wirecal.simulation import robot_with_errors  # noqa: E402

MM, DEG = 1e-3, math.pi / 180
N_POSES = 10_000  # drawn; the default run compares the first N_COMPARED
N_COMPARED = seeds(2_000, N_POSES)  # module docstring
FOLDER = Path(__file__).resolve().parents[2] / "examples" / "ur5-laser-tracker"
COLUMNS = (
    "q1=joint_1,q2=joint_2,q3=joint_3,q4=joint_4,q5=joint_5,q6=joint_6,"
    "x=x_t-x_dif,y=y_t-y_dif,z=z_t-z_dif,point=step_order"
)


def _fk(path: Path, axis_names, q: np.ndarray, tip: str | None = None) -> np.ndarray:
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    tip = tip or ("tcp" if "tcp" in urdf.link_map else "tool0")  # the TCP, else the flange
    out = np.empty((q.shape[0], 4, 4))
    for k in range(q.shape[0]):
        urdf.update_cfg(dict(zip(axis_names, q[k], strict=True)))
        out[k] = urdf.get_transform(tip, urdf.base_link)
    return out


def _calibrated(name: str):
    if name == "ur5-beta-tool-base":
        errors = {"j2.beta": 0.05 * DEG, "j3.beta": -0.03 * DEG, "j2.a": -0.3 * MM}
        errors |= {"j6.alpha": 0.04 * DEG, "j5.d": -0.5 * MM, "j4.theta": 0.1 * DEG}
        robot = robot_with_errors(load_robot("ur5"), errors)
        return robot.replace(tool=(0.01, -0.02, 0.15), base=(0.5, -0.2, 0.8, 0.01, -0.02, 1.2))
    if name == "irb120-mdh-beta-tool":
        robot = mdh_from_dh(load_robot("abb-irb120"))
        errors = {"j3.beta": 0.1 * DEG, "j2.a": 0.3 * MM, "j4.d": 0.2 * MM, "j5.alpha": 0.05 * DEG}
        return robot_with_errors(robot, errors).replace(tool=(0.0, 0.03, 0.1))
    return load_robot(name)


@pytest.mark.parametrize(
    "name",
    ["ur5", "ur10", "puma560", "abb-irb120", "ur5-beta-tool-base", "irb120-mdh-beta-tool"],
)
def test_exported_fk_equals_wirecal_on_random_poses(tmp_path, name):
    robot = _calibrated(name)
    path = tmp_path / "robot.urdf"
    save_urdf(robot, path)
    lim = robot.limits.clip(-math.pi, math.pi)
    q = np.random.default_rng(7).uniform(lim[:, 0], lim[:, 1], (N_POSES, robot.n_axes))
    q = q[:N_COMPARED]
    diff = np.abs(tcp_poses(robot, q) - _fk(path, robot.axis_names, q))
    assert diff[:, :3, 3].max() < 1e-9  # [m]
    assert diff[:, :3, :3].max() < 1e-9  # rotation entries


def test_real_ur5_calibration_through_the_urdf_predicts_the_same_errors(tmp_path):
    # calibrate as docs/real-data-ur5.md (frame fixed: the points are in the base frame)
    cal = tmp_path / "ur5-calibrated.yaml"
    args = [
        "calibrate",
        str(FOLDER / "robot.yaml"),
        str(FOLDER / "3D_UR5_uncalibrated_grid_cleaned.csv"),
    ]
    args += ["--columns", COLUMNS + ",validation=step_order%2", "--length-unit", "mm"]
    args += ["--angle-unit", "deg", "--model", "position", "--fix", "rig.*", "--sigma", "0.019"]
    assert main([*args, "-o", str(cal)]) == 0
    robot = load_robot(cal)
    urdf = tmp_path / "ur5-calibrated.urdf"
    assert main(["export", str(cal), "--format", "urdf", "-o", str(urdf)]) == 0
    nominal = load_robot(FOLDER / "robot.yaml")
    mapping = parse_column_mapping(COLUMNS)
    grid = read_measurements(
        FOLDER / "3D_UR5_uncalibrated_grid_cleaned.csv",
        nominal,
        columns=parse_column_mapping(COLUMNS + ",validation=step_order%2"),
        length_unit="mm",
        angle_unit="deg",
    ).validation()
    rnd = read_measurements(
        FOLDER / "3D_UR5_uncalibrated_random_cleaned.csv",
        nominal,
        columns=mapping,
        length_unit="mm",
        angle_unit="deg",
    )
    assert len(grid) == 500 and len(rnd) == 20
    for data in (grid, rnd):
        ours_mm = 1e3 * np.linalg.norm(tcp_positions(robot, data.q) - data.points, axis=1)
        tip = _fk(urdf, robot.axis_names, data.q)[:, :3, 3]
        theirs_mm = 1e3 * np.linalg.norm(tip - data.points, axis=1)
        np.testing.assert_allclose(theirs_mm, ours_mm, rtol=0, atol=1e-6)  # [mm]
        assert ours_mm.mean() < 0.2  # the calibrated model (≈ 0.15 mm), not the nominal


def test_simulate_then_calibrate_a_urdf_born_ur5_through_the_cli(tmp_path):
    # the robot file of a URDF (convention urdf, TCP off the last axis), a truth drawn on the
    # joint origins (0.5 mm, 0.05°), a tracker of 0.1 µm: the calibration must bring the
    # validation error from millimetres to the noise
    import json

    robot = tmp_path / "ur5.yaml"
    urdf = Path(__file__).resolve().parents[1] / "data" / "urdf" / "ur5-description.urdf"
    assert main(["import", str(urdf), "-o", str(robot)]) == 0
    model = load_robot(robot).replace(tool=(0.02, 0.01, 0.1))
    from wirecal.io import save_robot

    save_robot(model, robot)
    data, truth = tmp_path / "sim.csv", tmp_path / "truth.yaml"
    args = ["simulate", "--robot", str(robot), "--tracker", "--tracker-sigma", "0.0001"]
    args += ["-n", "60", "--validation", "30", "-o", str(data), "--truth-out", str(truth)]
    assert main(args) == 0
    drawn = load_robot(truth).parameter_vector() - model.parameter_vector()
    assert np.abs(drawn).max() > 1e-4  # the truth differs from the nominal
    res = tmp_path / "res.json"
    args = ["calibrate", str(robot), str(data), "--model", "position", "--fix", "rig.*"]
    assert main([*args, "-o", str(tmp_path / "cal.yaml"), "--json", str(res)]) == 0
    result = json.loads(res.read_text())
    assert result["identifiability"]["rank"] == 27
    stats = result["validation"]["stats"]
    assert stats["position_before"]["rms_mm"] > 1.0
    assert stats["position_after"]["rms_mm"] < 1e-3
