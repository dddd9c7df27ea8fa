"""Issue 13.2 / 13.11 (found by the long fuzz budget): a single measured point out of the
robot's reach, and NUL bytes in a CSV, are refused with file and line — in every command
that reads measurements (evaluate as well as calibrate), not only where a fit notices."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import FileFormatError
from wirecal.geometry import transform_from_pose, transform_points
from wirecal.io import load_robot, read_measurements
from wirecal.kinematics import tcp_positions


def _write(path, q_deg, pts_mm):
    lines = ["# length_unit: mm, angle_unit: deg", "q1,q2,q3,q4,x,y,z"]
    lines += [",".join(f"{v:.9g}" for v in (*a, *p)) for a, p in zip(q_deg, pts_mm, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


@pytest.fixture
def poses():
    robot = load_robot("se4300")
    rng = np.random.default_rng(5)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q = lo + (hi - lo) * rng.uniform(0.2, 0.8, (12, robot.n_axes))
    # a tracker 3 m away, turned 40°: distances between points do not see the frame
    tracker2base = transform_from_pose([3.0, -1.0, 0.5, 0.0, 0.0, np.radians(40)])
    pts = transform_points(np.linalg.inv(tracker2base), tcp_positions(robot, q))
    return robot, np.degrees(q), pts * 1e3


def test_points_in_any_frame_pass(tmp_path, poses):
    robot, q, pts = poses
    f = tmp_path / "ok.csv"
    _write(f, q, pts + np.random.default_rng(1).normal(0, 0.05, pts.shape))
    ds = read_measurements(f, robot)
    assert ds.points.shape == (12, 3)


@pytest.mark.parametrize("offset_mm", [5000.0, -1e6])
def test_one_point_out_of_reach_is_refused_with_its_line(tmp_path, poses, offset_mm):
    robot, q, pts = poses
    pts = pts.copy()
    pts[6, 0] += offset_mm  # data row 7 = file line 9 (unit line, header)
    f = tmp_path / "bad.csv"
    _write(f, q, pts)
    with pytest.raises(FileFormatError, match=r"bad\.csv: line 9, column .*typo or a unit slip"):
        read_measurements(f, robot)


def test_a_point_off_by_a_small_error_is_left_to_the_fit(tmp_path, poses):
    # 30 mm off: a plausible gross error the fit's outlier flags name, not an impossible row
    robot, q, pts = poses
    pts = pts.copy()
    pts[3, 2] += 30.0
    f = tmp_path / "gross.csv"
    _write(f, q, pts)
    assert read_measurements(f, robot).n_rows == 12


def test_nul_byte_is_refused_with_line_and_character(tmp_path, poses):
    robot, q, pts = poses
    f = tmp_path / "nul.csv"
    _write(f, q, pts)
    data = f.read_bytes()
    cut = data.index(b"\n", data.index(b"\n", data.index(b"\n") + 1) + 1) + 5  # line 4
    f.write_bytes(data[:cut] + b"\x00" + data[cut:])
    with pytest.raises(FileFormatError, match=r"nul\.csv: line 4, character 5: a NUL byte"):
        read_measurements(f, robot)


def test_evaluate_refuses_the_corpus_file(tmp_path):
    from pathlib import Path

    from wirecal.cli import main

    corpus = Path(__file__).parents[2] / "data" / "bad" / "csv" / "point-1000x-one-row.csv"
    assert main(["evaluate", "se4300", str(corpus), "--json", str(tmp_path / "e.json")]) == 2
    assert not (tmp_path / "e.json").exists()


def _wire_file(path, readings_mm):
    lines = ["# length_unit: mm", "w1,w2,w3"]
    lines += [",".join(f"{v:.9g}" for v in r) for r in readings_mm]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _rig_readings():
    from wirecal.io import load_rig
    from wirecal.measurement import rig_readings

    rig = load_rig("paper-3wire")
    pts = np.array([[0.0, 0.0, -0.8], [0.3, -0.2, -1.1], [-0.4, 0.1, -0.9]])
    return rig, rig_readings(rig, pts) * 1e3  # mm


def test_wire_readings_that_no_point_can_give_are_refused_without_a_robot(tmp_path):
    rig, mm = _rig_readings()
    ok = tmp_path / "ok.csv"
    _wire_file(ok, mm)
    assert read_measurements(ok, (), rig).n_rows == 3
    metres = tmp_path / "metres.csv"
    _wire_file(metres, mm / 1e3)  # metres written under a mm declaration
    with pytest.raises(FileFormatError, match=r"metres\.csv: line 3, .*values look like metres"):
        read_measurements(metres, (), rig)
    # by hand: |a1 - a2| of the rig, both wires together shorter than that on one row
    a = np.array([w.anchor for w in rig.wires]) * 1e3
    gap = np.linalg.norm(a[0] - a[1])
    short = mm.copy()
    short[1, :2] = gap / 4  # line 4: w1 + w2 = gap / 2, far below the pulleys' distance
    bad = tmp_path / "short.csv"
    _wire_file(bad, short)
    with pytest.raises(FileFormatError, match=r"short\.csv: line 4, column 'w1', 'w2'"):
        read_measurements(bad, (), rig)


def test_no_robot_is_a_wirecal_error_not_a_type_error(tmp_path):
    from wirecal._errors import DataError

    rig, mm = _rig_readings()
    f = tmp_path / "ok.csv"
    _wire_file(f, mm)
    with pytest.raises(DataError, match=r"robot: expected a RobotModel or a list of axis names"):
        read_measurements(f, None, rig)
