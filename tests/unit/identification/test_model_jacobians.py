"""Analytic Jacobians of every residual model against central finite differences of its
residuals, at a parameter vector away from the nominal one (every parameter perturbed,
including beta, base, tool and the measurement frame)."""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import MODEL_CASES, ModelCase, RobotCase, random_poses, robot_cases

from wirecal.identification import DistanceModel, PositionModel
from wirecal.kinematics import tcp_positions

FD_STEP = 1e-6  # central-difference step [m or rad]
# Truncation error ~ h²·|r'''| ≈ 1e-12 and round-off ~ eps·|r|/h ≈ 1e-9 for |r| ≈ 3 m:
JAC_ATOL = 1e-8  # [m per m, or m per rad]

ROBOTS = robot_cases()


def central_differences(fun, x: np.ndarray, step: float = FD_STEP) -> np.ndarray:
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = step
        cols.append((fun(x + e) - fun(x - e)) / (2 * step))
    return np.stack(cols, axis=1)


def perturbed_x(model, rng: np.random.Generator) -> np.ndarray:
    """x0 moved by N(0, 5 mm) on lengths and N(0, 10 mrad) on angles, every parameter."""
    step = np.where(model.layout.is_angle(), 10e-3, 5e-3)
    return model.x0 + rng.normal(size=model.x0.shape) * step


@pytest.mark.parametrize("robot_case", ROBOTS, ids=lambda c: c.name)
@pytest.mark.parametrize("model_case", MODEL_CASES, ids=lambda c: c.name)
def test_analytic_jacobian_matches_central_differences_away_from_nominal(
    robot_case: RobotCase, model_case: ModelCase
):
    rng = np.random.default_rng(11)
    q = random_poses(robot_case.q_limits, 30, rng)
    model = model_case.build(robot_case, q, rng).model
    x = perturbed_x(model, rng)
    analytic = model.jacobian(x)
    numeric = central_differences(model.residuals, x)
    assert analytic.shape == (model.n_residuals, len(model.layout))
    np.testing.assert_allclose(analytic, numeric, rtol=0, atol=JAC_ATOL)  # [m/m, m/rad]


@pytest.mark.parametrize("robot_case", ROBOTS, ids=lambda c: c.name)
@pytest.mark.parametrize("model_case", MODEL_CASES, ids=lambda c: c.name)
def test_jacobian_at_nominal_matches_central_differences(
    robot_case: RobotCase, model_case: ModelCase
):
    # at x0 the nominal geometry has its exact zeros (a5 = 0, parallel axes): no special case
    rng = np.random.default_rng(12)
    q = random_poses(robot_case.q_limits, 20, rng)
    model = model_case.build(robot_case, q, rng).model
    numeric = central_differences(model.residuals, model.x0)
    np.testing.assert_allclose(model.jacobian(model.x0), numeric, rtol=0, atol=JAC_ATOL)


@pytest.mark.parametrize("robot_case", ROBOTS, ids=lambda c: c.name)
def test_position_structural_jacobian_equals_jacobian_on_exact_data(robot_case: RobotCase):
    # With measurements exactly consistent with x (true robot and true frame), replacing the
    # measurements by the model's predictions changes nothing.
    rng = np.random.default_rng(13)
    q = random_poses(robot_case.q_limits, 25, rng)
    measured = MODEL_CASES[0].build(robot_case, q, rng)
    model = measured.model
    x_true = np.concatenate([robot_case.truth.parameter_vector(), measured.rig2base_true])
    np.testing.assert_allclose(model.residuals(x_true), 0.0, atol=1e-12)  # [m]
    np.testing.assert_allclose(
        model.structural_jacobian(x_true), model.jacobian(x_true), rtol=0, atol=1e-12
    )  # [m/m, m/rad]


def test_position_residual_is_measured_in_base_minus_tcp():
    # r = rig2base(p_meas) − FK(q): a measured point 1 mm above the true TCP (in the base
    # frame) gives +1 mm in z, with the frame a pure translation.
    case = ROBOTS[0]
    rng = np.random.default_rng(14)
    q = random_poses(case.q_limits, 4, rng)
    tcp = tcp_positions(case.nominal, q)
    frame = np.array([0.5, -0.2, 0.1, 0.0, 0.0, 0.0])
    points = tcp - frame[:3] + np.array([0.0, 0.0, 1e-3])
    model = PositionModel.build(case.nominal, q, points, rig2base=frame)
    expected = np.tile([0.0, 0.0, 1e-3], 4)
    np.testing.assert_allclose(model.residuals(model.x0), expected, atol=1e-12)  # [m]


def test_distance_residual_is_measured_minus_model_length():
    case = ROBOTS[0]
    rng = np.random.default_rng(15)
    q = random_poses(case.q_limits, 5, rng)
    tcp = tcp_positions(case.nominal, q)
    # stretch the measured cloud by 1 % about its centroid: every distance grows by 1 %
    points = tcp.mean(axis=0) + 1.01 * (tcp - tcp.mean(axis=0))
    model = DistanceModel.build(case.nominal, q, points, pairs="consecutive")
    lengths = np.linalg.norm(np.diff(tcp, axis=0), axis=1)
    np.testing.assert_allclose(model.residuals(model.x0), 0.01 * lengths, atol=1e-12)  # [m]
    all_model = DistanceModel.build(case.nominal, q, points, pairs="all")
    assert all_model.n_residuals == 5 * 4 // 2
