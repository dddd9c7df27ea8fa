"""Axis-measurement (circle-point) registration on simulated sweeps with known meas2base."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.evaluation import register_by_axes
from wirecal.geometry import transform_from_pose
from wirecal.io import load_robot
from wirecal.kinematics import Axis, Joint, RobotModel, tcp_positions

D2R = np.pi / 180
SIGMA = 50e-6  # m: tracker-like noise per coordinate


def _kuka_like() -> RobotModel:
    # A generic 6R arm (KR-type DH) with a tool offset and a non-zero base2world, so that
    # neither sweep passes through an axis and "base" differs from DH frame 0.
    joints = (
        Joint("j1", 0.35, 0.675, -90 * D2R, 0.0),
        Joint("j2", 1.15, 0.0, 0.0, 0.0),
        Joint("j3", 0.041, 0.0, -90 * D2R, -90 * D2R),
        Joint("j4", 0.0, 1.2, 90 * D2R, 0.0),
        Joint("j5", 0.0, 0.0, -90 * D2R, 0.0),
        Joint("j6", 0.0, 0.215, 0.0, 0.0),
    )
    axes = tuple(Axis(f"a{k + 1}", (-170 * D2R, 170 * D2R)) for k in range(6))
    return RobotModel(
        "kr", "dh", joints, axes, base=(0.2, -0.1, 0.05, 0.01, -0.02, 0.3), tool=(0.05, 0.02, 0.1)
    )


def _sweeps(robot, q_mid, ranges_deg, n=25):
    out = []
    for axis, (lo, hi) in enumerate(ranges_deg):
        q = np.tile(q_mid, (n, 1))
        q[:, axis] = np.linspace(lo, hi, n) * D2R
        out.append(q)
    return out


def _measure(robot, q, meas2base, sigma, rng):
    base2meas = np.linalg.inv(meas2base)
    p = tcp_positions(robot, q) @ base2meas[:3, :3].T + base2meas[:3, 3]
    return p + sigma * rng.normal(size=p.shape)


def _pose_error(estimate, truth):
    """Error of an estimated meas2base as the base-frame displacement ``estimate @
    inv(truth)``: (shift of the base origin [m], small-rotation vector [rad])."""
    d = estimate @ np.linalg.inv(truth)
    r = d[:3, :3]
    w = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return np.concatenate([d[:3, 3], w])


SE4300_Q = np.array([10.0, 20.0, -40.0, 30.0]) * D2R
SE4300_RANGES = [(-150.0, 150.0), (-40.0, 80.0)]
KR_Q = np.array([20.0, -60.0, 30.0, 10.0, 40.0, -20.0]) * D2R
KR_RANGES = [(-160.0, 160.0), (-120.0, -10.0)]


@pytest.mark.parametrize(
    ("robot", "q_mid", "ranges"),
    [(load_robot("se4300"), SE4300_Q, SE4300_RANGES), (_kuka_like(), KR_Q, KR_RANGES)],
    ids=["se4300", "6-axis"],
)
def test_noise_free_sweeps_recover_meas2base_exactly(robot, q_mid, ranges):
    rng = np.random.default_rng(21)
    meas2base = transform_from_pose(np.r_[rng.uniform(-3, 3, 3), rng.uniform(-np.pi, np.pi, 3)])
    q1, q2 = _sweeps(robot, q_mid, ranges)
    p1, p2 = (_measure(robot, q, meas2base, 0.0, rng) for q in (q1, q2))
    reg = register_by_axes(robot, q1, p1, q2, p2)
    np.testing.assert_allclose(reg.meas2base, meas2base, atol=1e-9)  # m and rad
    # The base points of the model and the registered measurements coincide.
    p_base = p1 @ reg.meas2base[:3, :3].T + reg.meas2base[:3, 3]
    np.testing.assert_allclose(p_base, tcp_positions(robot, q1), atol=1e-9)  # m


def test_se4300_axis_frame_matches_the_classical_construction():
    # Classically: z along axis 1, x along the common normal towards axis 2. For the SE4300
    # the q2 sweep circles a line parallel to joint 2 (the parallelogram), at the radius
    # a1 + a4 = 0.390 + 0.225 = 0.615 m from axis 1, and z1 ⟂ z2 (α1 = −90°).
    robot = load_robot("se4300")
    q1, q2 = _sweeps(robot, SE4300_Q, SE4300_RANGES)
    reg = register_by_axes(robot, q1, tcp_positions(robot, q1), q2, tcp_positions(robot, q2))
    np.testing.assert_allclose(reg.axis_distance, 0.615, atol=1e-9)  # m
    np.testing.assert_allclose(reg.axis_angle, np.pi / 2, atol=1e-9)  # rad
    np.testing.assert_allclose(reg.frame2base[:3, 2], [0, 0, 1], atol=1e-12)  # z = axis 1
    # x along the radial direction of the arm at q1 = 10° (θ1 = θ1,offset + q1 = 10°), up to
    # the sign fixed by z1 × z2.
    radial = np.array([np.cos(10 * D2R), np.sin(10 * D2R), 0.0])
    np.testing.assert_allclose(abs(reg.frame2base[:3, 0] @ radial), 1.0, atol=1e-12)
    np.testing.assert_allclose(reg.frame2base[:2, 3], 0.0, atol=1e-9)  # m: origin on axis 1


def _registration_vector(robot, q1, q2, p1, p2, truth):
    return _pose_error(register_by_axes(robot, q1, p1, q2, p2).meas2base, truth)


def test_noisy_registration_is_within_the_noise_predicted_tolerance():
    # Prediction: first-order propagation of the point noise, C = σ² J Jᵀ with J the
    # central-difference derivative of the 6 registration errors with respect to all
    # 2·25·3 measured coordinates. Check: a Monte-Carlo over 200 seeds has no bias (mean
    # within 4 standard errors of 0) and a spread that matches the prediction (±25 %), and
    # every seed lies within the stated tolerance of 4 predicted standard deviations.
    robot = load_robot("se4300")
    rng = np.random.default_rng(5)
    truth = transform_from_pose([1.2, -0.4, 0.3, 0.2, -0.1, 2.0])
    q1, q2 = _sweeps(robot, SE4300_Q, SE4300_RANGES)
    c1, c2 = (_measure(robot, q, truth, 0.0, rng) for q in (q1, q2))
    x0 = np.concatenate([c1.ravel(), c2.ravel()])
    n1 = c1.size

    def f(x):
        return _registration_vector(
            robot, q1, q2, x[:n1].reshape(-1, 3), x[n1:].reshape(-1, 3), truth
        )

    h = 1e-7
    jac = np.empty((6, x0.size))
    for k in range(x0.size):
        e = np.zeros_like(x0)
        e[k] = h
        jac[:, k] = (f(x0 + e) - f(x0 - e)) / (2 * h)
    predicted_std = SIGMA * np.sqrt(np.diag(jac @ jac.T))

    trials = 200
    errors = np.array([f(x0 + SIGMA * rng.normal(size=x0.size)) for _ in range(trials)])
    bias_limit = 4 * predicted_std / np.sqrt(trials)
    assert np.all(np.abs(errors.mean(axis=0)) <= bias_limit), (errors.mean(axis=0), bias_limit)
    np.testing.assert_allclose(errors.std(axis=0, ddof=1), predicted_std, rtol=0.25)
    tolerance = 4 * predicted_std
    assert np.all(np.abs(errors) <= tolerance)
    # Specification: with σ = 0.05 mm and two 25-point sweeps the registration adds less
    # than 0.15 mm at the base origin and 0.2 mrad in rotation (4σ per component); the
    # rotation about axis 1 is the weakest (it rests on the axis-2 direction from a 120° arc).
    assert tolerance[:3].max() < 0.15e-3
    assert tolerance[3:].max() < 0.2e-3


def test_a_sweep_row_where_two_axes_moved_is_named():
    robot = load_robot("se4300")
    q1, q2 = _sweeps(robot, SE4300_Q, SE4300_RANGES)
    q1[7, 2] += 0.01
    p1, p2 = tcp_positions(robot, q1), tcp_positions(robot, q2)
    with pytest.raises(DataError, match="sweep of axis q1: row 7 moves q1 and q3; only q1 may"):
        register_by_axes(robot, q1, p1, q2, p2)


def test_a_sweep_in_which_the_axis_does_not_move_is_rejected():
    robot = load_robot("se4300")
    q1, q2 = _sweeps(robot, SE4300_Q, SE4300_RANGES)
    q2[:, 1] = q2[0, 1]
    p1, p2 = tcp_positions(robot, q1), tcp_positions(robot, q2)
    with pytest.raises(DataError, match="sweep of axis q2: axis q2 does not move"):
        register_by_axes(robot, q1, p1, q2, p2)


def test_sweeps_of_parallel_axes_are_rejected():
    robot = load_robot("se4300")
    # Joints 2 and 3 of the SE4300 are parallel (α2 = 0).
    q2 = np.tile(SE4300_Q, (25, 1))
    q2[:, 1] = np.linspace(-40, 80, 25) * D2R
    q3 = np.tile(SE4300_Q, (25, 1))
    q3[:, 2] = np.linspace(-100, 0, 25) * D2R
    p2, p3 = tcp_positions(robot, q2), tcp_positions(robot, q3)
    with pytest.raises(DataError, match="the two axes are parallel"):
        register_by_axes(robot, q2, p2, q3, p3, axes=(1, 2))


def test_point_and_axis_rows_must_match():
    robot = load_robot("se4300")
    q1, q2 = _sweeps(robot, SE4300_Q, SE4300_RANGES)
    p1, p2 = tcp_positions(robot, q1), tcp_positions(robot, q2)
    with pytest.raises(DataError, match="sweep of axis q2: 25 rows of axis values but 24 points"):
        register_by_axes(robot, q1, p1, q2, p2[:-1])


def test_non_finite_axis_values_name_the_row():
    robot = load_robot("se4300")
    q1, q2 = _sweeps(robot, SE4300_Q, SE4300_RANGES)
    p1, p2 = tcp_positions(robot, q1), tcp_positions(robot, q2)
    q1[4, 0] = np.nan
    with pytest.raises(DataError, match=r"sweep of axis q1: axis values: row 4 is not finite"):
        register_by_axes(robot, q1, p1, q2, p2)


def test_prismatic_and_unknown_axes_are_rejected():
    robot = RobotModel(
        "rp",
        "dh",
        (Joint("r", 0.1, 0.2, -90 * D2R, 0.0), Joint("p", 0.0, 0.3, 0.0, 0.0, kind="prismatic")),
    )
    q = np.zeros((3, 2))
    q[:, 0] = [0.0, 0.5, 1.0]
    with pytest.raises(ModelError, match="axis p is not revolute"):
        register_by_axes(robot, q, tcp_positions(robot, q), q, tcp_positions(robot, q))
    with pytest.raises(ModelError, match="axes\\[1\\] = 5 is not an axis index"):
        register_by_axes(robot, q, tcp_positions(robot, q), q, q, axes=(0, 5))
