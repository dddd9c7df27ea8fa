"""Forward kinematics of the built-in robots against published tables and hand-derived poses.

Expected values never come from wirecal's FK: they are hand derivations or the numpy DH
product of ``kin_models.dh_chain`` evaluated on the manufacturer's table typed in here.
"""

from __future__ import annotations

import numpy as np
import pytest
from kin_models import dh_chain

from wirecal.io import load_robot
from wirecal.kinematics import flange_poses, tcp_positions

DEG = np.pi / 180.0
MM = 1e-3

# Universal Robots' published standard DH tables (a [m], d [m], alpha [rad], theta offset).
UR_TABLES = {
    "ur5": [
        (0.0, 0.089159, np.pi / 2, 0.0),
        (-0.425, 0.0, 0.0, 0.0),
        (-0.39225, 0.0, 0.0, 0.0),
        (0.0, 0.10915, np.pi / 2, 0.0),
        (0.0, 0.09465, -np.pi / 2, 0.0),
        (0.0, 0.0823, 0.0, 0.0),
    ],
    "ur10": [
        (0.0, 0.1273, np.pi / 2, 0.0),
        (-0.612, 0.0, 0.0, 0.0),
        (-0.5723, 0.0, 0.0, 0.0),
        (0.0, 0.163941, np.pi / 2, 0.0),
        (0.0, 0.1157, -np.pi / 2, 0.0),
        (0.0, 0.0922, 0.0, 0.0),
    ],
}


def test_se4300_nominal_tcp_at_all_axes_zero_is_the_hand_derived_point() -> None:
    """Table 3 at q = 0: θ = (0, −90°, 138°, −48°, 0); the arm plane is xz, links 2 and 3
    at −90° and 48° (cumulative), link 4 horizontal, flange 160 mm below the wrist:
    x = 390 + 1300 cos 48° + 225 = 1484.870 mm, z = 1220 − 1300 sin 48° − 160 = 93.912 mm."""
    robot = load_robot("se4300")
    tcp_mm = tcp_positions(robot, np.zeros((1, 4)))[0] / MM
    np.testing.assert_allclose(tcp_mm, [1484.870, 0.000, 93.912], atol=5e-4)  # mm, 3 decimals
    exact = [390 + 1300 * np.cos(48 * DEG) + 225, 0.0, 1220 - 1300 * np.sin(48 * DEG) - 160]
    np.testing.assert_allclose(tcp_mm, exact, atol=1e-9)  # mm


@pytest.mark.parametrize("name", ["ur5", "ur10"])
def test_ur_flange_matches_an_independent_product_of_the_published_dh_table(name: str) -> None:
    robot = load_robot(name)
    q = np.random.default_rng(42).uniform(-2 * np.pi, 2 * np.pi, size=(25, 6))
    expected = np.stack([dh_chain(UR_TABLES[name], qi) for qi in q])
    np.testing.assert_allclose(flange_poses(robot, q), expected, atol=1e-12)  # m and unitless


@pytest.mark.parametrize(
    ("name", "q_deg", "flange_mm"),
    [
        # all zero: arm stretched along −x: (a2 + a3, −(d4 + d6), d1 − d5)
        ("ur5", [0, 0, 0, 0, 0, 0], [-817.25, -191.45, 89.159 - 94.65]),
        ("ur10", [0, 0, 0, 0, 0, 0], [-1184.3, -256.141, 127.3 - 115.7]),
        # q2 = −90°: upper arm and forearm vertical, wrist 2 offset along −x:
        # (−d5, −(d4 + d6), d1 − a2 − a3)
        ("ur5", [0, -90, 0, 0, 0, 0], [-94.65, -191.45, 89.159 + 425 + 392.25]),
        ("ur10", [0, -90, 0, 0, 0, 0], [-115.7, -256.141, 127.3 + 612 + 572.3]),
        # q1 = 90° turns the zero pose about z: (x, y) -> (−y, x)
        ("ur5", [90, 0, 0, 0, 0, 0], [191.45, -817.25, 89.159 - 94.65]),
    ],
)
def test_ur_flange_at_hand_checkable_poses(
    name: str, q_deg: list[float], flange_mm: list[float]
) -> None:
    robot = load_robot(name)
    got_mm = flange_poses(robot, np.deg2rad([q_deg]))[0, :3, 3] / MM
    np.testing.assert_allclose(got_mm, flange_mm, atol=1e-9)  # mm


def test_ur5_flange_orientation_at_zero_is_a_quarter_turn_about_x() -> None:
    """All θ = 0: every x axis stays the base x axis, the alphas add up to 90° about x."""
    robot = load_robot("ur5")
    rotation = flange_poses(robot, np.zeros((1, 6)))[0, :3, :3]
    np.testing.assert_allclose(rotation, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)


def test_abb_irb120_flange_at_the_calibration_position_is_abb_tool0() -> None:
    """ABB: at all axes zero tool0 is at (374, 0, 630) mm = (302 + 72, 0, 290 + 270 + 70)
    with quaternion (0.7071, 0, 0.7071, 0), i.e. Ry(90°): flange z forward, x down."""
    robot = load_robot("abb-irb120")
    pose = flange_poses(robot, np.zeros((1, 6)))[0]
    np.testing.assert_allclose(pose[:3, 3] / MM, [374.0, 0.0, 630.0], atol=1e-9)  # mm
    np.testing.assert_allclose(pose[:3, :3], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)


def test_abb_irb120_axis2_forward_and_axis3_down_move_the_flange_as_abb_defines() -> None:
    """ABB's sign convention: +axis 2 tilts the upper arm forward, +axis 3 lowers the
    forearm. At q2 = 90°: upper arm horizontal forward, forearm pointing down."""
    robot = load_robot("abb-irb120")
    got_mm = flange_poses(robot, np.deg2rad([[0, 90, 0, 0, 0, 0]]))[0, :3, 3] / MM
    np.testing.assert_allclose(got_mm, [270 + 70, 0.0, 290 - 302 - 72], atol=1e-9)  # mm
    got_mm = flange_poses(robot, np.deg2rad([[0, 0, 90, 0, 0, 0]]))[0, :3, 3] / MM
    np.testing.assert_allclose(got_mm, [70, 0.0, 290 + 270 - 302 - 72], atol=1e-9)  # mm


@pytest.mark.parametrize(
    ("q_deg", "flange_mm"),
    [
        # Corke's qz: (a2 + a3, −d3, d4)
        ([0, 0, 0, 0, 0, 0], [431.8 + 20.3, -150.05, 431.8]),
        # Corke's qr ("ready", arm straight up): (a3, −d3, a2 + d4)
        ([0, 90, -90, 0, 0, 0], [20.3, -150.05, 431.8 + 431.8]),
    ],
)
def test_puma560_flange_at_the_toolbox_reference_poses(
    q_deg: list[float], flange_mm: list[float]
) -> None:
    robot = load_robot("puma560")
    got_mm = flange_poses(robot, np.deg2rad([q_deg]))[0, :3, 3] / MM
    np.testing.assert_allclose(got_mm, flange_mm, atol=1e-9)  # mm


def test_fk_of_a_hundred_thousand_ur5_poses_is_one_vectorised_call() -> None:
    robot = load_robot("ur5")
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(100_000, 6))
    tcp = tcp_positions(robot, q)
    assert tcp.shape == (100_000, 3)
    pick = rng.choice(100_000, size=10, replace=False)
    expected = np.stack([dh_chain(UR_TABLES["ur5"], q[k])[:3, 3] for k in pick])
    np.testing.assert_allclose(tcp[pick], expected, atol=1e-12)  # m
