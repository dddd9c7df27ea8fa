"""The real UR5 laser-tracker example (examples/ur5-laser-tracker): the source data against
the nominal model its README gives, computed here with numpy independently of wirecal, and
the same files as wirecal reads them with the example's column mappings."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wirecal.io import load_column_mapping, load_robot, parse_column_mapping, read_measurements
from wirecal.kinematics import tcp_positions

FOLDER = Path(__file__).resolve().parents[2] / "examples" / "ur5-laser-tracker"
GRID = FOLDER / "3D_UR5_uncalibrated_grid_cleaned.csv"
RANDOM = FOLDER / "3D_UR5_uncalibrated_random_cleaned.csv"

# README.md of the data: UR5 standard DH [mm, deg], SMR 31 mm along the flange z axis
A_MM = np.array([0.0, -425.0, -392.25, 0.0, 0.0, 0.0])
ALPHA_DEG = np.array([90.0, 0.0, 0.0, 90.0, -90.0, 0.0])
D_MM = np.array([89.159, 0.0, 0.0, 109.15, 94.65, 82.3])
TOOL_MM = np.array([0.0, 0.0, 31.0])


def dh_tcp_mm(q_deg: np.ndarray) -> np.ndarray:
    """TCP in the base frame [mm] by T = prod Rz(q) Tz(d) Tx(a) Rx(alpha), shape (n, 3)."""
    q = np.radians(q_deg)
    n = q.shape[0]
    pose = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    for i in range(6):
        ct, st = np.cos(q[:, i]), np.sin(q[:, i])
        ca, sa = np.cos(np.radians(ALPHA_DEG[i])), np.sin(np.radians(ALPHA_DEG[i]))
        link = np.zeros((n, 4, 4))
        link[:, 0, :] = np.stack([ct, -st * ca, st * sa, A_MM[i] * ct], axis=1)
        link[:, 1, :] = np.stack([st, ct * ca, -ct * sa, A_MM[i] * st], axis=1)
        link[:, 2, :] = [0.0, sa, ca, D_MM[i]]
        link[:, 3, 3] = 1.0
        pose = pose @ link
    return pose[:, :3, 3] + pose[:, :3, :3] @ TOOL_MM


def source(path: Path) -> dict[str, np.ndarray]:
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    return {
        "step": table[:, 0],
        "target": table[:, 1:4],
        "dif": table[:, 4:7],
        "q_deg": table[:, 7:13],
    }


def test_hand_written_dh_reproduces_the_ur5_zero_pose():
    # all joints at 0: x = a2 + a3, y = -(d4 + d6 + tool), z = d1 - d5 (UR5 "zero" pose)
    tcp = dh_tcp_mm(np.zeros((1, 6)))
    np.testing.assert_allclose(
        tcp, [[-425.0 - 392.25, -(109.15 + 82.3 + 31.0), 89.159 - 94.65]], atol=1e-9
    )  # mm


@pytest.mark.parametrize("path", [GRID, RANDOM], ids=["grid", "random"])
def test_targets_are_the_nominal_forward_kinematics(path):
    data = source(path)
    # README says 0.01 mm; the data agree to 0.093 mm, mostly a constant -0.089 mm along base z
    np.testing.assert_allclose(dh_tcp_mm(data["q_deg"]), data["target"], atol=0.1)  # mm
    offset = (dh_tcp_mm(data["q_deg"]) - data["target"]).mean(axis=0)
    np.testing.assert_allclose(offset, [0.0, 0.0, -0.089], atol=0.01)  # mm


def test_measured_points_give_the_published_mean_error_on_the_random_set():
    data = source(RANDOM)
    measured = data["target"] - data["dif"]
    error = np.linalg.norm(measured - dh_tcp_mm(data["q_deg"]), axis=1)
    # published: mean absolute position error before compensation 2.5664 mm
    np.testing.assert_allclose(error.mean(), 2.5664, atol=0.01)  # mm
    # the opposite sign reading (target + dif) is as close: the data do not fix the sign
    other = np.linalg.norm(data["target"] + data["dif"] - dh_tcp_mm(data["q_deg"]), axis=1)
    np.testing.assert_allclose(other.mean(), 2.5664, atol=0.01)  # mm


@pytest.mark.parametrize(
    ("mapping", "path", "kind"),
    [("columns-grid.yaml", GRID, "grid"), ("columns.yaml", RANDOM, "random")],
)
def test_source_files_load_with_the_column_mappings(mapping, path, kind):
    # the source columns by numpy (above) against the reader with the example's mapping
    data = source(path)
    d = read_measurements(
        path,
        load_robot("ur5"),
        columns=load_column_mapping(FOLDER / mapping),
        length_unit="mm",
        angle_unit="deg",
    )
    assert d.axis_names == ("q1", "q2", "q3", "q4", "q5", "q6")
    assert d.ignored_columns == ()  # every source column is used
    np.testing.assert_allclose(d.q, np.radians(data["q_deg"]), rtol=1e-15, atol=0)  # rad
    np.testing.assert_allclose(d.points, (data["target"] - data["dif"]) * 1e-3, atol=1e-15)  # m
    assert d.point_ids.tolist() == data["step"].astype(int).tolist()
    if kind == "grid":
        expected = ["calibration" if s % 2 == 0 else "validation" for s in data["step"]]
        assert d.split.tolist() == expected
    else:  # every row is a pose of the test set
        assert d.split.tolist() == [""] * len(data["step"])
    assert d.rows[0] == 2  # header, then the data


def test_inline_mapping_reads_as_the_yaml_file():
    inline = (
        "q1=joint_1,q2=joint_2,q3=joint_3,q4=joint_4,q5=joint_5,q6=joint_6,"
        "x=x_t-x_dif,y=y_t-y_dif,z=z_t-z_dif,point=step_order,validation=step_order % 2"
    )
    robot = load_robot("ur5")
    a, b = (
        read_measurements(GRID, robot, columns=m, length_unit="mm", angle_unit="deg")
        for m in (parse_column_mapping(inline), load_column_mapping(FOLDER / "columns-grid.yaml"))
    )
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.split.tolist() == b.split.tolist()


def test_example_robot_file_is_the_readme_model():
    data = source(GRID)
    robot = load_robot(FOLDER / "robot.yaml")
    tcp_m = tcp_positions(robot, np.radians(data["q_deg"]))
    np.testing.assert_allclose(tcp_m * 1e3, dh_tcp_mm(data["q_deg"]), atol=1e-9)  # mm
