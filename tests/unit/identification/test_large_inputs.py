"""Large inputs (issue 13.9) and the covariance shared by the solve and planning (11.5).

The position model's Jacobian is assembled a block of poses at a time, straight into the
columns the fit needs: its peak memory stays near the size of its output instead of
several full copies of the robot's (n, 3, 39) parameter Jacobian. The covariance of the
solve and of planning's predicted stds is one function, checked against the plain inverse
of JᵀJ.
"""

from __future__ import annotations

import tracemalloc

import numpy as np

from wirecal.identification import PositionModel, calibrate, parameter_covariance, parameter_units
from wirecal.identification._blocks import BLOCK
from wirecal.io import load_robot
from wirecal.kinematics import parameter_jacobian, tcp_positions
from wirecal.planning import assess_design


def _position_model(n: int, seed: int = 0) -> PositionModel:
    robot = load_robot("ur5")
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, robot.n_axes))
    return PositionModel.build(robot, q, tcp_positions(robot, q) + rng.normal(0, 1e-5, (n, 3)))


def test_jacobian_columns_over_several_blocks_match_the_parameter_jacobian():
    model = _position_model(BLOCK + 123)  # two blocks, the second partial
    x = model.x0 + np.random.default_rng(1).normal(0, 1e-3, model.x0.shape)
    cols = np.array([0, 3, 7, 12, 20, 35, model.n_robot + 1, model.n_robot + 5])
    got = model.jacobian_columns(x, cols)
    jr = parameter_jacobian(model.robot, model.q, x[: model.n_robot])  # one pass, all poses
    robot = cols < model.n_robot
    assert got.shape == (3 * model.n_poses, cols.size)
    np.testing.assert_allclose(got[:, robot], -jr[:, :, cols[robot]].reshape(-1, robot.sum()))
    # the frame columns against central differences of the residuals
    h = 1e-7
    for j in np.flatnonzero(~robot):
        e = np.zeros_like(x)
        e[cols[j]] = h
        fd = (model.residuals(x + e) - model.residuals(x - e)) / (2 * h)
        np.testing.assert_allclose(got[:, j], fd, atol=1e-7)


def test_jacobian_columns_peak_memory_stays_near_the_output():
    model = _position_model(40_000)
    cols = np.flatnonzero(np.ones(len(model.layout), dtype=bool))[::2]  # 23 of 45 columns
    out_bytes = 3 * model.n_poses * cols.size * 8
    model.jacobian_columns(model.x0, cols)  # warm-up (imports, caches)
    tracemalloc.start()
    try:
        model.jacobian_columns(model.x0, cols)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # what remains beside the output: one block's chain and Jacobian (~12 MB) and the frame
    # columns of every pose; the old assembly (full Jacobian, per-joint columns,
    # concatenation, selection) peaked at ~7× the output
    assert peak < 2.0 * out_bytes, (peak / 1e6, out_bytes / 1e6)


def test_parameter_covariance_is_the_inverse_normal_matrix():
    rng = np.random.default_rng(3)
    units = np.array([1.0, 1.0, 0.5, 2.0])  # metres and radians per unit (any positive)
    for m in (6, 400):  # short: SVD of the Jacobian; tall: of its R factor
        jac = rng.normal(size=(m, 4)) * np.array([1.0, 1e3, 1e-2, 3.0])
        cov, s = parameter_covariance(jac, units, 2.5e-9)
        np.testing.assert_allclose(cov, 2.5e-9 * np.linalg.inv(jac.T @ jac), rtol=1e-9)
        np.testing.assert_allclose(s, np.linalg.svd(jac * units, compute_uv=False), rtol=1e-12)


def test_planning_and_the_solve_share_the_covariance():
    """assess_design's predicted std and calibrate's reported std come from the same
    formula: on noise-free tracker data (σ̂ → the stated σ by construction here), they
    agree once calibrate's σ̂ is replaced by planning's σ."""
    robot = load_robot("ur5")
    rng = np.random.default_rng(5)
    q = rng.uniform(-np.pi, np.pi, (60, robot.n_axes))
    sigma = 1e-5
    noise = rng.normal(0, sigma, (60, 3))
    model = PositionModel.build(robot, q, tcp_positions(robot, q) + noise)
    result = calibrate(model)
    design = assess_design("position", robot, q, None, sigma, q[:5])
    fitted = np.flatnonzero(result.identifiability.identifiable)
    names = tuple(model.layout.names[k] for k in fitted)
    assert names == design.names
    # calibrate: σ̂² (JᵀJ)⁻¹ at the solution; planning: σ² (JᵀJ)⁻¹ at the nominal robot
    jb = model.jacobian_columns(result.x, fitted)
    units = parameter_units(model.layout)[fitted]
    cov, _ = parameter_covariance(jb, units, result.sigma_hat**2)
    np.testing.assert_allclose(result.std[fitted], np.sqrt(np.diag(cov)), rtol=1e-9)
    np.testing.assert_allclose(design.std, result.std[fitted] * sigma / result.sigma_hat, rtol=0.02)
