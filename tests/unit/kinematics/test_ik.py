"""Inverse kinematics: SE4300 closed form and the numerical solver, failures as results."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import ModelError
from wirecal.io import load_robot
from wirecal.kinematics import (
    Axis,
    axis_jacobian,
    flange_poses,
    ik_numeric,
    ik_se4300,
    tcp_poses,
    tcp_positions,
)

DEG = np.pi / 180.0


def _wrapped(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def _se4300_axes(robot, n: int, rng: np.random.Generator) -> np.ndarray:
    """Axis values well inside the (assumed) limits, q4 within ±180°, with the wrist in
    front of the waist axis (the branch the closed form returns) [rad]."""
    lo = np.deg2rad([-150, -35, -110, -170])
    hi = np.deg2rad([150, 75, 10, 170])
    q = rng.uniform(lo, hi, size=(4 * n, 4))
    flange = flange_poses(robot, q)[:, :3, 3]
    front = flange[:, 0] * np.cos(q[:, 0]) + flange[:, 1] * np.sin(q[:, 0]) > 0.1  # m
    return q[front][:n]


def _regular_ur5_axes(robot, n: int, rng: np.random.Generator) -> np.ndarray:
    """UR5 axis values away from the elbow (q3 = 0, π), wrist (q5 = 0, π) and shoulder
    singularities: smallest singular value of the 6x6 axis Jacobian ≥ 0.05 [rad]."""
    q = rng.uniform(-np.pi, np.pi, size=(10 * n, 6))
    sign = rng.choice([-1.0, 1.0], size=(10 * n, 2))
    q[:, 2] = rng.uniform(0.5, 2.6, size=10 * n) * sign[:, 0]
    q[:, 4] = rng.uniform(0.3, 2.8, size=10 * n) * sign[:, 1]
    sigma = np.linalg.svd(axis_jacobian(robot, q, orientation=True), compute_uv=False)
    return q[sigma[:, -1] >= 0.05][:n]


def test_se4300_closed_form_recovers_the_axes_with_a_tool_offset_and_flange_yaw() -> None:
    robot = load_robot("se4300").replace(tool=(0.12, -0.05, -0.25))
    q = _se4300_axes(robot, 200, np.random.default_rng(1))
    pose = tcp_poses(robot, q)
    # flange yaw read off the flange x axis (the flange z axis stays vertical)
    yaw = np.arctan2(pose[:, 1, 0], pose[:, 0, 0])
    result = ik_se4300(robot, pose[:, :3, 3], yaw)
    assert np.all(result.status == "ok")
    np.testing.assert_allclose(_wrapped(result.q - q), 0.0, atol=1e-9)  # rad
    np.testing.assert_allclose(result.position_error, 0.0, atol=1e-9)  # m


def test_se4300_closed_form_without_yaw_keeps_q4_zero() -> None:
    robot = load_robot("se4300").replace(tool=(0.08, 0.03, -0.1))
    q = _se4300_axes(robot, 100, np.random.default_rng(2))
    q[:, 3] = 0.0
    result = ik_se4300(robot, tcp_positions(robot, q))
    assert np.all(result.status == "ok")
    np.testing.assert_allclose(_wrapped(result.q - q), 0.0, atol=1e-9)  # rad


def test_se4300_closed_form_reports_unreachable_and_joint_limit_targets() -> None:
    robot = load_robot("se4300")
    beyond_limit = np.deg2rad([[0.0, 100.0, -30.0, 0.0]])  # q2 limit is 85°
    targets = np.vstack([[10.0, 0.0, 0.5], tcp_positions(robot, beyond_limit)])  # m
    result = ik_se4300(robot, targets)
    assert list(result.status) == ["unreachable", "joint_limits"]
    assert np.all(np.isnan(result.q[0]))
    np.testing.assert_allclose(result.q[1], beyond_limit[0], atol=1e-9)  # rad


def test_se4300_closed_form_refuses_a_calibrated_model() -> None:
    robot = load_robot("se4300")
    joints = list(robot.joints)
    joints[1] = joints[1].__class__(joints[1].name, joints[1].a, 0.001, 0.001, joints[1].theta)
    with pytest.raises(ModelError, match="use ik_numeric"):
        ik_se4300(robot.replace(joints=tuple(joints)), [[1.5, 0.0, 0.1]])


def test_numeric_ik_recovers_ur5_pose_with_orientation_from_a_perturbed_start() -> None:
    robot = load_robot("ur5")
    rng = np.random.default_rng(3)
    q = _regular_ur5_axes(robot, 50, rng)
    target = tcp_poses(robot, q)
    start = q + rng.normal(0.0, 0.05, size=q.shape)
    result = ik_numeric(robot, target[:, :3, 3], rotations=target[:, :3, :3], q0=start)
    assert np.all(result.status == "ok")
    np.testing.assert_allclose(result.position_error, 0.0, atol=1e-9)  # m
    np.testing.assert_allclose(result.orientation_error, 0.0, atol=1e-9)  # rad
    np.testing.assert_allclose(result.q, q, atol=1e-7)  # rad, same branch as the start


def test_numeric_ik_solves_on_a_calibrated_model_from_the_nominal_solution() -> None:
    nominal = load_robot("ur5").replace(tool=(0.0, 0.0, 0.031))
    rng = np.random.default_rng(4)
    p = nominal.parameter_vector()
    errors = 1e-3 * rng.standard_normal(p.size)  # 1 mm on lengths [m], 1 mrad on angles [rad]
    calibrated = nominal.with_parameter_vector(p + errors)
    q_nominal = _regular_ur5_axes(nominal, 30, rng)
    target = tcp_poses(nominal, q_nominal)  # what the program asks for
    for model, params in ((calibrated, None), (nominal, p + errors)):
        result = ik_numeric(
            model, target[:, :3, 3], rotations=target[:, :3, :3], q0=q_nominal, params=params
        )
        assert np.all(result.status == "ok")
        reached = tcp_poses(calibrated, result.q)
        np.testing.assert_allclose(reached[:, :3, 3], target[:, :3, 3], atol=1e-9)  # m
        np.testing.assert_allclose(reached[:, :3, :3], target[:, :3, :3], atol=1e-9)
        # the corrected axes differ from the nominal ones by about the parameter errors
        assert 1e-5 < np.max(np.abs(result.q - q_nominal)) < 0.1  # rad


def test_numeric_ik_reports_an_out_of_reach_target_as_unreachable() -> None:
    robot = load_robot("ur5")
    reachable = tcp_poses(robot, np.deg2rad([[10, -60, 80, -100, 70, 20]]))
    positions = np.vstack([reachable[0, :3, 3], [3.0, 0.0, 0.5]])  # 3 m: UR5 reach ≈ 0.85 m
    rotations = np.stack([reachable[0, :3, :3]] * 2)
    result = ik_numeric(robot, positions, rotations=rotations, q0=np.zeros((1, 6)))
    assert result.status[1] == "unreachable"
    assert result.position_error[1] > 2.0  # m
    assert result.status[0] == "ok"


def test_numeric_ik_reports_a_solution_beyond_an_axis_limit_as_joint_limits() -> None:
    ur5 = load_robot("ur5")
    limited = ur5.replace(
        axes=(Axis("q1", (-10 * DEG, 10 * DEG)), *ur5.axes[1:]),
    )
    q_true = np.deg2rad([[90, -60, 80, -100, 70, 20]])
    target = tcp_poses(ur5, q_true)
    start = q_true + 0.02
    result = ik_numeric(limited, target[:, :3, 3], rotations=target[:, :3, :3], q0=start)
    assert result.status[0] == "joint_limits"
    np.testing.assert_allclose(result.q, q_true, atol=1e-7)  # rad


def test_numeric_ik_reports_a_stopped_solve_of_a_reachable_target_as_not_converged() -> None:
    robot = load_robot("ur5")
    target = tcp_poses(robot, np.deg2rad([[10, -60, 80, -100, 70, 20]]))
    result = ik_numeric(
        robot, target[:, :3, 3], rotations=target[:, :3, :3], q0=np.zeros((1, 6)), max_iter=2
    )
    assert result.status[0] == "not_converged"
    assert result.iterations == 2


def test_numeric_ik_with_flange_yaw_solves_a_calibrated_se4300_from_the_closed_form() -> None:
    nominal = load_robot("se4300")
    rng = np.random.default_rng(6)
    p = nominal.parameter_vector()
    errors = 1e-3 * rng.standard_normal(p.size)  # 1 mm on lengths [m], 1 mrad on angles [rad]
    errors[-9:] = 0.0  # base and tool nominal
    calibrated = nominal.with_parameter_vector(p + errors)
    q_true = _se4300_axes(nominal, 20, rng)
    pose = tcp_poses(nominal, q_true)
    yaw = np.arctan2(pose[:, 1, 0], pose[:, 0, 0])
    start = ik_se4300(nominal, pose[:, :3, 3], yaw)
    result = ik_numeric(calibrated, pose[:, :3, 3], yaw=yaw, q0=start.q)
    assert np.all(result.status == "ok")
    reached = tcp_poses(calibrated, result.q)
    np.testing.assert_allclose(reached[:, :3, 3], pose[:, :3, 3], atol=1e-9)  # m
    reached_yaw = np.arctan2(reached[:, 1, 0], reached[:, 0, 0])
    np.testing.assert_allclose(_wrapped(reached_yaw - yaw), 0.0, atol=1e-6)  # rad
