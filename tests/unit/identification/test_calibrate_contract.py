"""The solver front door: one behavioural contract for every method, the result's
uncertainty fields, and every bad-input path."""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import (
    MM,
    random_frame,
    random_poses,
    se4300,
    se4300_truth,
    to_frame,
)

from wirecal._errors import DataError, ModelError
from wirecal.identification import (
    LOSSES,
    METHODS,
    DistanceModel,
    PositionModel,
    calibrate,
)
from wirecal.kinematics import tcp_positions

SIGMA = 0.05 * MM  # tracker noise per coordinate [m]


def se4300_position(n=50, seed=21, sigma=None, noise=0.0):
    """SE4300 (Table 2 truth) measured in a random tracker frame, frame known or free."""
    rng = np.random.default_rng(seed)
    robot = se4300()
    q = random_poses(robot.limits, n, rng)
    frame = random_frame(rng)
    tcp = tcp_positions(se4300_truth(), q) + noise * rng.normal(size=(n, 3))
    return PositionModel.build(robot, q, to_frame(tcp, frame), rig2base=frame, sigma=sigma)


# -- one contract, every method --------------------------------------------------------------------


def test_every_documented_method_is_covered_by_the_contract():
    assert set(METHODS) == {"trf", "lm"}
    assert set(LOSSES) == {"linear", "soft_l1", "huber", "cauchy"}


@pytest.mark.parametrize("method", METHODS)
def test_method_reaches_the_hand_derived_solution_on_noise_free_data(method):
    # j1.a = 392 + (220 − 225) = 387 mm (test_known_truth); the palletizer's flange stays
    # vertical, so d5 = −158 − (−160) = 2 mm moves the TCP like a tool offset along z: the
    # tool (free by default) carries it, j1.d and j5.d stay nominal
    result = calibrate(se4300_position(), fix="rig.*", method=method)
    assert result.success, result.message
    assert result.method == method and result.loss == "linear"
    values = result.values()
    np.testing.assert_allclose(values["j1.a"], 387.0 * MM, atol=1e-9)  # [m]
    np.testing.assert_allclose(values["tool.z"], 2.0 * MM, atol=1e-9)  # [m]
    assert values["j1.d"] == 0.0 and values["j5.d"] == -160.0 * MM
    np.testing.assert_allclose(values["j2.a"], 1218.0 * MM, atol=1e-9)  # [m]
    np.testing.assert_allclose(values["j3.a"], 1303.0 * MM, atol=1e-9)  # [m]
    assert result.after.rms < 1e-9  # [m]
    assert result.nfev >= 1


def test_trf_and_lm_give_the_same_solution_on_noise_free_data():
    model = se4300_position()
    trf = calibrate(model, method="trf")
    lm = calibrate(model, method="lm")
    ident = trf.identifiability.identifiable
    np.testing.assert_array_equal(ident, lm.identifiability.identifiable)
    np.testing.assert_allclose(trf.x, lm.x, rtol=0, atol=1e-9)  # [m, rad]


@pytest.mark.parametrize("method", METHODS)
def test_method_agrees_with_the_linear_solution_on_noisy_data(method):
    # near the optimum the problem is linear: one Gauss–Newton step from the fit (numpy lstsq
    # on the analytic Jacobian of the identified columns) must not move it
    model = se4300_position(noise=SIGMA, seed=22)
    result = calibrate(model, method=method)
    cols = np.flatnonzero(result.identifiability.identifiable)
    jac = model.jacobian(result.x)[:, cols]
    step, *_ = np.linalg.lstsq(jac, -model.residuals(result.x), rcond=None)
    # measured: ≤ 9e-10 m for both methods, 1e-5 of a std
    assert np.max(np.abs(step)) < 1e-8  # [m or rad]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("loss", ["linear", "soft_l1"])
def test_iteration_cap_is_reported_not_raised(method, loss):
    result = calibrate(se4300_position(), method=method, loss=loss, max_nfev=1)
    assert result.success is False
    assert result.status == 0  # least_squares: max_nfev reached
    assert "maximum number of function evaluations" in result.message
    assert np.all(np.isfinite(result.x))


@pytest.mark.parametrize("method", METHODS)
def test_method_result_carries_consistent_statistics(method):
    model = se4300_position(noise=SIGMA, sigma=SIGMA, seed=23)
    result = calibrate(model, method=method)
    r = result.identifiability.rank
    assert result.dof == model.n_residuals - r
    # σ̂ from the residuals, computed here
    res = model.residuals(result.x)
    np.testing.assert_allclose(result.sigma_hat, np.sqrt(res @ res / result.dof), rtol=1e-12)
    np.testing.assert_allclose(result.after.rms, np.sqrt(np.mean(res**2)), rtol=1e-12)
    np.testing.assert_allclose(result.residuals, res, atol=1e-15)  # [m]
    assert result.before.rms > 10 * result.after.rms  # 1.7 mm before, 0.05 mm after


# -- uncertainty -----------------------------------------------------------------------------------


def _fd_jacobian(fun, x, cols, step=1e-7):
    out = []
    for k in cols:
        e = np.zeros_like(x)
        e[k] = step
        out.append((fun(x + e) - fun(x - e)) / (2 * step))
    return np.stack(out, axis=1)


def test_std_is_sigma_hat_sqrt_diag_inverse_normal_matrix_from_finite_differences():
    model = se4300_position(noise=SIGMA, seed=24)
    result = calibrate(model)
    cols = np.flatnonzero(result.identifiability.identifiable)
    jac = _fd_jacobian(model.residuals, result.x, cols)
    res = model.residuals(result.x)
    s2 = res @ res / (res.size - cols.size)
    cov = s2 * np.linalg.inv(jac.T @ jac)
    np.testing.assert_allclose(result.std[cols], np.sqrt(np.diag(cov)), rtol=1e-5)
    np.testing.assert_allclose(result.covariance, cov, rtol=1e-5, atol=1e-18)
    assert np.all(np.isnan(np.delete(result.std, cols)))


def test_predicted_tcp_error_has_one_positive_value_per_pose():
    model = se4300_position(noise=SIGMA, seed=25)
    result = calibrate(model)
    q_val = random_poses(model.robot.limits, 37, np.random.default_rng(26))
    pred = result.predicted_tcp_error(q_val)
    assert pred.shape == (37,)
    assert np.all(np.isfinite(pred)) and np.all(pred > 0)
    # a tracker with σ = 0.05 mm and 50 poses: the predicted error is a fraction of σ·√3
    assert np.all(pred < 3 * np.sqrt(3) * SIGMA)
    assert result.predicted_tcp_error(q_val[0]).shape == (1,)


def test_predicted_tcp_error_scales_with_the_noise():
    # same noise pattern times 2: σ̂ doubles, the Jacobian hardly moves
    small = calibrate(se4300_position(noise=SIGMA, seed=27))
    large = calibrate(se4300_position(noise=2 * SIGMA, seed=27))
    q_val = random_poses(se4300().limits, 20, np.random.default_rng(28))
    ratio = large.predicted_tcp_error(q_val) / small.predicted_tcp_error(q_val)
    np.testing.assert_allclose(ratio, 2.0, rtol=1e-3)


def test_chi2_block_is_present_only_with_a_stated_sigma():
    with_sigma = calibrate(se4300_position(noise=SIGMA, sigma=SIGMA, seed=29))
    assert with_sigma.chi2 is not None
    assert {"statistic", "dof", "p_value", "ratio"} <= with_sigma.chi2.keys()
    res = with_sigma.residuals
    np.testing.assert_allclose(with_sigma.chi2["statistic"], res @ res / SIGMA**2, rtol=1e-12)
    assert with_sigma.chi2["dof"] == with_sigma.dof
    np.testing.assert_allclose(
        with_sigma.chi2["ratio"], with_sigma.chi2["statistic"] / with_sigma.dof, rtol=1e-12
    )
    assert 0.0 <= with_sigma.chi2["p_value"] <= 1.0
    without = calibrate(se4300_position(noise=SIGMA, seed=29))
    assert without.chi2 is None


# -- bad input -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def model():
    return se4300_position()


def test_unknown_method_is_a_data_error(model):
    with pytest.raises(DataError, match=r"method must be one of trf, lm, got 'dogbox'"):
        calibrate(model, method="dogbox")


def test_unknown_loss_is_a_data_error(model):
    with pytest.raises(DataError, match=r"loss must be one of .*got 'arctan'"):
        calibrate(model, loss="arctan")


def test_bounds_with_lm_are_a_data_error(model):
    lo, hi = model.x0 - 1.0, model.x0 + 1.0
    with pytest.raises(DataError, match=r"bounds need method 'trf'"):
        calibrate(model, method="lm", bounds=(lo, hi))


def test_fewer_residuals_than_identifiable_parameters_is_a_data_error():
    # 3 poses give 9 residuals; with the frame known their rank is 9 = residuals
    rng = np.random.default_rng(30)
    robot = se4300()
    q = random_poses(robot.limits, 3, rng)
    small = PositionModel.build(robot, q, tcp_positions(robot, q))
    with pytest.raises(DataError, match=r"9 residuals for 9 identifiable parameters"):
        calibrate(small, fix="rig.*")


@pytest.mark.parametrize("arg", ["free", "fix"])
def test_pattern_that_matches_nothing_is_a_model_error(model, arg):
    with pytest.raises(ModelError, match=r"parameter pattern 'j9\.\*' matches no parameter"):
        calibrate(model, **{arg: ["j1.a", "j9.*"]})


@pytest.mark.parametrize("kind", ["position", "distance"])
@pytest.mark.parametrize(
    ("points", "why"),
    [
        (lambda p: np.where(np.arange(p.size).reshape(p.shape) == 7, np.nan, p), "nan"),
        (lambda p: p[:-1], "too few rows"),
        (lambda p: p[:, :2], "two columns"),
        (lambda p: p.ravel(), "flat"),
    ],
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_bad_measured_points_are_a_data_error(kind, points, why):
    rng = np.random.default_rng(31)
    robot = se4300()
    q = random_poses(robot.limits, 6, rng)
    bad = points(tcp_positions(robot, q))
    build = PositionModel.build if kind == "position" else DistanceModel.build
    with pytest.raises(DataError, match=rf"{kind} model: expected 6 finite measured points"):
        build(robot, q, bad)


def test_non_finite_axis_values_are_a_data_error():
    robot = se4300()
    q = random_poses(robot.limits, 4, np.random.default_rng(32))
    p = tcp_positions(robot, q)
    q[2, 1] = np.inf
    with pytest.raises(DataError, match=r"axis values must be finite"):
        PositionModel.build(robot, q, p)


def test_axis_values_of_the_wrong_width_are_rejected():
    robot = se4300()
    q = random_poses(robot.limits, 4, np.random.default_rng(33))
    with pytest.raises(ModelError, match=r"expected axis values with shape \(n_poses, 4\)"):
        PositionModel.build(robot, q[:, :3], tcp_positions(robot, q))


def test_distance_model_rejects_one_pose_unknown_pairs_and_coincident_points():
    robot = se4300()
    q = random_poses(robot.limits, 4, np.random.default_rng(34))
    p = tcp_positions(robot, q)
    with pytest.raises(DataError, match=r"needs at least 2 poses"):
        DistanceModel.build(robot, q[:1], p[:1])
    with pytest.raises(DataError, match=r"must be 'consecutive' or 'all', got 'random'"):
        DistanceModel.build(robot, q, p, pairs="random")
    p[2] = p[1]
    with pytest.raises(DataError, match=r"poses 2 and 3 are at the same point"):
        DistanceModel.build(robot, q, p)


def test_rig2base_of_the_wrong_length_is_a_data_error():
    robot = se4300()
    q = random_poses(robot.limits, 4, np.random.default_rng(35))
    with pytest.raises(DataError, match=r"rig2base: expected 6 finite values"):
        model = PositionModel.build(robot, q, tcp_positions(robot, q), rig2base=[1.0, 2.0, 3.0])
        calibrate(model)


# -- argument checks of build and calibrate ---------------------------------------------------


def test_non_finite_rig2base_is_a_data_error():
    robot = se4300()
    q = random_poses(robot.limits, 10, np.random.default_rng(36))
    with pytest.raises(DataError, match=r"rig2base"):
        model = PositionModel.build(robot, q, tcp_positions(robot, q), rig2base=[np.nan] * 6)
        calibrate(model)


def test_bounds_of_the_wrong_shape_are_a_data_error(model):
    with pytest.raises(DataError, match=r"bounds"):
        calibrate(model, bounds=(np.zeros(3), np.ones(3)))


def test_bounds_that_exclude_the_start_are_a_data_error(model):
    with pytest.raises(DataError, match=r"bounds"):
        calibrate(model, bounds=(model.x0 + 1e-3, model.x0 + 2e-3))


def test_non_positive_f_scale_is_a_data_error(model):
    with pytest.raises(DataError, match=r"f_scale"):
        calibrate(model, loss="huber", f_scale=-1.0)


def test_non_positive_iteration_cap_is_a_data_error(model):
    with pytest.raises(DataError, match=r"max_nfev"):
        calibrate(model, max_nfev=0)


def test_negative_sigma_is_a_data_error():
    robot = se4300()
    q = random_poses(robot.limits, 10, np.random.default_rng(37))
    with pytest.raises(DataError, match=r"sigma"):
        PositionModel.build(robot, q, tcp_positions(robot, q), sigma=-1e-5)
