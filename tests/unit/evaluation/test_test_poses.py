"""ISO 9283 cube and test poses on a gantry with a known answer, an RRR arm and the SE4300."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.evaluation import cycle_program, iso_cube, iso_pose_offsets
from wirecal.io import load_robot
from wirecal.kinematics import Axis, Joint, RobotModel, ik_se4300, tcp_positions

D2R = np.pi / 180


def _gantry() -> RobotModel:
    # Three prismatic axes; the chain maps (q1, q2, q3) to TCP (q2, q3, q1) exactly, so the
    # workspace is the box x ∈ [0, 1], y ∈ [0, 2], z ∈ [0, 0.5] m and the largest
    # axis-aligned cube in it has edge min(1, 2, 0.5) = 0.5 m.
    joints = (
        Joint("z", 0, 0, -90 * D2R, -90 * D2R, kind="prismatic"),
        Joint("x", 0, 0, 90 * D2R, -90 * D2R, kind="prismatic"),
        Joint("y", 0, 0, 0, 0, kind="prismatic"),
    )
    axes = (Axis("z", (0.0, 0.5)), Axis("x", (0.0, 1.0)), Axis("y", (0.0, 2.0)))
    return RobotModel("gantry", "dh", joints, axes)


def _rrr_arm() -> RobotModel:
    # A simple elbow arm: waist about z, shoulder and elbow about horizontal axes.
    joints = (
        Joint("waist", 0.1, 0.4, -90 * D2R, 0.0),
        Joint("shoulder", 0.5, 0.0, 0.0, -90 * D2R),
        Joint("elbow", 0.45, 0.0, 0.0, 0.0),
    )
    axes = tuple(Axis(n, (-150 * D2R, 150 * D2R)) for n in ("q1", "q2", "q3"))
    return RobotModel("rrr", "dh", joints, axes)


def _assert_valid_cube(robot, cube):
    # Independent of the search: FK of the returned axis values gives the test poses, within
    # the limits, and the poses sit where ISO 9283 §6.8.3 puts them.
    np.testing.assert_allclose(tcp_positions(robot, cube.q), cube.positions, atol=1e-8)  # m
    assert robot.within_limits(cube.q).all()
    np.testing.assert_allclose(cube.positions[0], cube.centre, atol=1e-15)  # m: P1 = centre
    diagonal = np.sqrt(3.0) * cube.edge
    gaps = np.linalg.norm(cube.positions[1:] - cube.plane_corners, axis=1)
    np.testing.assert_allclose(gaps, 0.1 * diagonal, atol=1e-12)  # m: 10 % of the diagonal
    # The plane corners are cube corners and lie on one plane through the centre.
    assert all(np.isclose(cube.corners, c).all(axis=1).any() for c in cube.plane_corners)
    rel = cube.plane_corners - cube.centre
    np.testing.assert_allclose(np.linalg.det(rel[:3]), 0.0, atol=1e-12)  # m³: coplanar
    np.testing.assert_allclose(np.ptp(cube.corners, axis=0), cube.edge, atol=1e-12)  # m


def test_pose_offsets_are_at_ten_percent_of_the_diagonal_from_the_corners():
    # Half edge 1: corner (1, 1, 1) is sqrt(3) from the centre; the diagonal is 2 sqrt(3);
    # 10 % of it from the corner is 0.2 sqrt(3), i.e. 0.8 of the way out: (0.8, 0.8, 0.8).
    off = iso_pose_offsets()
    np.testing.assert_allclose(off[0], 0.0, atol=0)
    np.testing.assert_allclose(np.abs(off[1:]), 0.8, atol=1e-15)


def test_gantry_cube_is_the_largest_box_cube():
    robot = _gantry()
    cube = iso_cube(robot, n_samples=1000, n_centres=16, rng=np.random.default_rng(0))
    _assert_valid_cube(robot, cube)
    assert 0.49 <= cube.edge <= 0.5 + 1e-9
    np.testing.assert_allclose(cube.centre[2], 0.25, atol=0.005)  # m: centred in z


def test_rrr_arm_cube_is_valid_and_reaches_the_check_grid():
    robot = _rrr_arm()
    cube = iso_cube(
        robot, n_samples=1500, n_centres=16, n_starts=1, n_refine=8, rng=np.random.default_rng(1)
    )
    _assert_valid_cube(robot, cube)
    # Every corner is within the arm's reach 0.5 + 0.45 = 0.95 m of the shoulder circle.
    assert cube.edge > 0.2


@pytest.fixture(scope="module")
def se4300_cube():
    robot = load_robot("se4300")
    return robot, iso_cube(robot, rng=np.random.default_rng(3))


def test_se4300_cube_is_reachable_by_the_closed_form_ik(se4300_cube):
    robot, cube = se4300_cube
    _assert_valid_cube(robot, cube)
    h = 0.5 * cube.edge
    g = np.linspace(-1, 1, 3)
    grid = cube.centre + h * np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    points = np.vstack([grid, cube.positions])
    ok = ik_se4300(robot, points, elbow=1).success | ik_se4300(robot, points, elbow=-1).success
    assert ok.all()


def test_se4300_cube_cannot_grow_by_five_percent_at_its_centre(se4300_cube):
    robot, cube = se4300_cube
    h = 0.5 * cube.edge * 1.05
    g = np.linspace(-1, 1, 3)
    grid = cube.centre + h * np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    points = np.vstack([grid, cube.centre + h * iso_pose_offsets()])
    ok = ik_se4300(robot, points, elbow=1).success | ik_se4300(robot, points, elbow=-1).success
    assert not ok.all()


def test_cycle_program_repeats_the_five_poses(se4300_cube):
    _, cube = se4300_cube
    prog = cycle_program(cube, 30)
    assert prog.q.shape == (150, 4)
    np.testing.assert_array_equal(prog.q[5 * 7 + 3], cube.q[3])
    np.testing.assert_array_equal(prog.pose[:6], [0, 1, 2, 3, 4, 0])
    np.testing.assert_array_equal(prog.cycle[[0, 4, 5, 149]], [0, 0, 1, 29])
    assert prog.names == ("P1", "P2", "P3", "P4", "P5")


def test_cycle_program_rejects_zero_cycles(se4300_cube):
    with pytest.raises(DataError, match="n_cycles: expected a whole number >= 1, got 0"):
        cycle_program(se4300_cube[1], 0)


def test_iso_cube_needs_finite_limits():
    robot = _rrr_arm().replace(axes=(Axis("q1"), Axis("q2"), Axis("q3")))
    with pytest.raises(DataError, match=r"axes \['q1', 'q2', 'q3'\] need finite limits"):
        iso_cube(robot, rng=np.random.default_rng(0))


def test_iso_cube_rejects_a_grid_without_corners():
    with pytest.raises(
        DataError,
        match=r"n_grid \(check points per edge, 2 = the corners\): expected a whole number >= 2",
    ):
        iso_cube(_gantry(), n_grid=1, rng=np.random.default_rng(0))


def test_se4300_flange_axis_stays_at_the_middle_of_its_limits(se4300_cube):
    # The tool is on the flange axis, so q4 does not move the TCP; its limits are ±300°,
    # whose middle is 0.
    _, cube = se4300_cube
    np.testing.assert_allclose(cube.q[:, 3], 0.0, atol=1e-12)  # rad
