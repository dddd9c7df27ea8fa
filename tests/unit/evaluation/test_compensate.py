"""Compensation of targets: calibrated IK from the nominal solution, filtered targets, per-row
status. Known answers come from zero-offset errors whose correction is worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.evaluation import compensate, nominal_solution
from wirecal.geometry import rot_z
from wirecal.io import load_robot
from wirecal.kinematics import tcp_poses, tcp_positions
from wirecal.simulation import robot_with_errors

D2R = np.pi / 180
SE4300_TARGETS = np.array([[1.5, 0.3, 0.5], [2.0, -0.5, 1.0], [1.2, 1.1, -0.4]])  # m


def test_a_waist_zero_offset_is_undone_on_axis_1_alone():
    # True robot: θ1 = θ1,offset + δ + q1. Reaching the same point needs q1 − δ and the same
    # other axes; the kept flange yaw (ψ = θ1 + θ5) then needs q4 unchanged too. The filtered
    # target is the nominal FK at q1 − δ: the target turned by −δ about the base z axis.
    nominal = load_robot("se4300")
    delta = 0.2 * D2R  # at most 2.06 m × 0.2° = 7.2 mm: within the 10 mm correction limit
    calibrated = robot_with_errors(nominal, {"j1.theta": delta})
    comp = compensate(nominal, calibrated, SE4300_TARGETS)
    assert comp.status.tolist() == ["ok"] * 3
    assert comp.orientation == "yaw" and not comp.orientation_given
    expected_q = comp.q_start - np.array([delta, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(comp.q, expected_q, atol=1e-9)  # rad
    np.testing.assert_allclose(
        comp.filtered_positions, SE4300_TARGETS @ rot_z(-delta).T, atol=1e-9
    )  # m
    np.testing.assert_allclose(comp.position_error, 0.0, atol=1e-9)  # m


def test_the_nominal_start_is_the_closed_form_solution_of_the_se4300():
    # By hand for the nominal SE4300 (tool at the flange centre, θ1,offset = 0): the waist
    # angle of a target is atan2(y, x).
    nominal = load_robot("se4300")
    q = nominal_solution(nominal, SE4300_TARGETS)
    np.testing.assert_allclose(
        q[:, 0], np.arctan2(SE4300_TARGETS[:, 1], SE4300_TARGETS[:, 0]), atol=1e-12
    )  # rad
    np.testing.assert_allclose(tcp_positions(nominal, q), SE4300_TARGETS, atol=1e-9)  # m


def test_compensating_with_the_nominal_model_changes_nothing():
    nominal = load_robot("se4300")
    comp = compensate(nominal, nominal, SE4300_TARGETS, yaw=[0.1, -0.2, 0.3])
    assert comp.orientation == "yaw" and comp.orientation_given
    np.testing.assert_allclose(comp.q, comp.q_start, atol=1e-9)  # rad
    np.testing.assert_allclose(comp.shift, 0.0, atol=1e-9)  # m
    np.testing.assert_allclose(comp.filtered_yaw, [0.1, -0.2, 0.3], atol=1e-9)  # rad


def test_a_given_flange_yaw_is_reached_by_the_calibrated_model():
    nominal = load_robot("se4300")
    calibrated = robot_with_errors(nominal, {"j1.theta": 0.2 * D2R, "j5.theta": -0.4 * D2R})
    yaw = np.array([0.5, 1.0, -0.7])
    comp = compensate(nominal, calibrated, SE4300_TARGETS, yaw=yaw)
    poses = tcp_poses(calibrated, comp.q)
    np.testing.assert_allclose(np.arctan2(poses[:, 1, 0], poses[:, 0, 0]), yaw, atol=1e-9)  # rad
    np.testing.assert_allclose(poses[:, :3, 3], SE4300_TARGETS, atol=1e-9)  # m
    # By hand: the position needs q1 = q1,nom − 0.2°; ψ = θ1 + θ5 = (q1 + 0.2°) + (q4 − 0.4°)
    # (offsets 0) equals the nominal ψ only with q4 = q4,nom + 0.4°.
    np.testing.assert_allclose(comp.q[:, 0] - comp.q_start[:, 0], -0.2 * D2R, atol=1e-9)  # rad
    np.testing.assert_allclose(comp.q[:, 3] - comp.q_start[:, 3], 0.4 * D2R, atol=1e-9)  # rad


def test_a_six_axis_arm_keeps_the_taught_configuration_and_orientation():
    # UR5 with a zero offset δ on axis 6 (tool on the axis 6 line): position unchanged, the
    # orientation kept from the nominal solution at the taught axes ⇒ q6 − δ, others equal.
    nominal = load_robot("ur5")
    delta = 0.5 * D2R
    calibrated = robot_with_errors(nominal, {"j6.theta": delta})
    q_taught = np.array([[0.3, -1.2, 1.4, -1.0, -1.5, 0.2], [-0.8, -0.7, -1.5, 0.4, 1.2, -0.6]])
    targets = tcp_positions(nominal, q_taught)
    comp = compensate(nominal, calibrated, targets, q0=q_taught)
    assert comp.orientation == "rotation" and not comp.orientation_given
    np.testing.assert_allclose(comp.q_start, q_taught, atol=1e-8)  # rad
    np.testing.assert_allclose(comp.q, q_taught - [0, 0, 0, 0, 0, delta], atol=1e-8)  # rad
    # filtered orientation = nominal FK at the corrected axes = R_taught · Rz(−δ)
    r_taught = tcp_poses(nominal, q_taught)[:, :3, :3]
    np.testing.assert_allclose(comp.filtered_rotations, r_taught @ rot_z(-delta), atol=1e-8)


def test_unreachable_and_limit_violating_targets_are_reported_per_row():
    nominal = load_robot("se4300")
    # q1 = atan2(y, x) = 170° is outside the waist limits ±160°; (9, 0, 0) m is beyond reach.
    at_170 = 1.8 * np.array([np.cos(170 * D2R), np.sin(170 * D2R), 0.0]) + [0, 0, 0.3]
    targets = np.vstack([SE4300_TARGETS[0], at_170, [9.0, 0.0, 0.0]])
    comp = compensate(nominal, robot_with_errors(nominal, {"j2.a": 1e-3}), targets)
    assert comp.status.tolist() == ["ok", "joint_limits", "unreachable"]
    assert comp.ok.tolist() == [True, False, False]
    assert comp.position_error[2] > 5.0  # m: the distance still to go


def test_bad_targets_and_mismatched_models_are_rejected():
    se, ur = load_robot("se4300"), load_robot("ur5")
    with pytest.raises(ModelError, match="compensation needs the calibrated model of the same"):
        compensate(se, ur, SE4300_TARGETS)
    with pytest.raises(DataError, match=r"targets: expected shape \(n_targets, 3\)"):
        compensate(se, se, np.zeros((2, 2)))
    with pytest.raises(DataError, match=r"targets\[1\] is not finite"):
        compensate(se, se, [[1.5, 0, 0.5], [np.nan, 0, 0]])
    with pytest.raises(DataError, match="has 4 axes: a full orientation target needs at least 6"):
        compensate(se, se, SE4300_TARGETS, rotations=np.tile(np.eye(3), (3, 1, 1)))
    with pytest.raises(DataError, match="give either rotations or yaw, not both"):
        compensate(ur, ur, SE4300_TARGETS, rotations=np.tile(np.eye(3), (3, 1, 1)), yaw=0.0)
    with pytest.raises(DataError, match=r"rotations\[0\] is not a rotation matrix"):
        compensate(ur, ur, SE4300_TARGETS, rotations=np.tile(2 * np.eye(3), (3, 1, 1)))
    with pytest.raises(DataError, match=r"rotations: expected shape \(3, 3, 3\)"):
        compensate(ur, ur, SE4300_TARGETS, rotations=np.eye(3))
    with pytest.raises(DataError, match=r"yaw\[2\] is not finite"):
        compensate(se, se, SE4300_TARGETS, yaw=[0.0, 0.0, np.inf])
    with pytest.raises(DataError, match="q0: expected 1 or 3 rows"):
        compensate(se, se, SE4300_TARGETS, q0=np.zeros((2, 4)))
