"""Statistical behaviour of the identification with a tracker's noise (σ = 0.05 mm per
coordinate): predicted vs empirical parameter spread and TCP error over N noise seeds, the
chi-square ratio, and the robust fit with 3 % corrupted poses.

Seeds: N = 100 in the default run (~10 s CPU), N = 200 with ``WIRECAL_STUDY=full`` (~21 s).
Every bound is computed from N: a parameter's empirical std within 3 of its standard errors
1/√(2(N−1)) of the predicted one (15 % at 200, 21.3 % at 100); the mean within 4 standard
errors σ/√N of the noise-free solution; the χ² ratio's mean within 3.5 of its standard
errors √(2/134)/√N (0.030 at 200, 0.043 at 100). The validation TCP error's ratio to its
prediction keeps ±15 %: a seed's squared error is a quadratic form of the estimate's error
with k ≥ 1 effective dimensions, so its RMS over N seeds has a relative standard error
½√(2/k)/√N ≤ 7.1 % at N = 100 (5 % at 200): 15 % is at least 2.1 (3) of them.

Self-contained: the truths are built here (the SE4300 from the paper's Table 2, a UR5 with
errors where a Hayati parameterisation can represent them). About 15 s in all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from study_size import seeds

from wirecal.geometry import transform_from_pose
from wirecal.identification import LOSSES, METHODS, PositionModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import RobotModel, robot_layout, tcp_positions

MM = 1e-3  # [m]
SIGMA = 0.05 * MM  # tracker noise per coordinate [m]
N_POSES = 50
N_VALIDATION = 200
N_SEEDS = seeds(100, 200)  # module docstring
DH = ("j*.a", "j*.d", "j*.alpha", "j*.theta")
UR5_HAYATI = ("j*.a", "j*.alpha", "j*.theta", "j1.d", "j2.d", "j5.d", "j6.d", "j2.beta", "j3.beta")


def _se4300_truth(nominal: RobotModel) -> RobotModel:
    # Luo et al. (2017) Table 2 "simulated error model": a = [392, 1218, 1303, 220, 0] mm,
    # d5 = −158 mm; alpha and theta as nominal (Table 3)
    layout = robot_layout(nominal)
    changes = {"j1.a": 392, "j2.a": 1218, "j3.a": 1303, "j4.a": 220, "j5.d": -158}
    return nominal.with_parameter_vector(
        layout.pack({k: v * MM for k, v in changes.items()}, default=nominal.parameter_vector())
    )


def _ur5_truth(nominal: RobotModel) -> RobotModel:
    # mm / mrad errors on parameters the Hayati set represents exactly
    layout = robot_layout(nominal)
    changes = {
        "j1.a": 0.8 * MM,
        "j2.a": -1.1 * MM,
        "j3.a": 0.6 * MM,
        "j2.d": 0.9 * MM,
        "j2.alpha": 1.2e-3,
        "j3.theta": -0.7e-3,
        "j2.beta": 0.5e-3,
        "j3.beta": -0.9e-3,
        "j6.d": 1.0 * MM,
    }
    x = nominal.parameter_vector()
    for name, dx in changes.items():
        x[layout.index(name)] += dx
    return nominal.with_parameter_vector(x)


def _to_frame(points: np.ndarray, rig2base: np.ndarray) -> np.ndarray:
    t = transform_from_pose(rig2base)
    return (points - t[:3, 3]) @ t[:3, :3]


@dataclass(frozen=True)
class Setup:
    name: str
    nominal: RobotModel
    truth: RobotModel
    free: tuple[str, ...]
    limits: np.ndarray


SETUPS = [
    Setup(
        "se4300",
        load_robot("se4300"),
        _se4300_truth(load_robot("se4300")),
        (*DH, "rig.*"),
        load_robot("se4300").limits,
    ),
    Setup(
        "ur5",
        load_robot("ur5"),
        _ur5_truth(load_robot("ur5")),
        (*UR5_HAYATI, "rig.*"),
        np.tile([-np.pi, np.pi], (6, 1)),
    ),
]


@dataclass(frozen=True)
class MonteCarlo:
    x: np.ndarray  # (n_seeds, rank) identified base-set values [m, rad]
    std: np.ndarray  # (n_seeds, rank) predicted std [m, rad]
    tcp_rms: np.ndarray  # (n_seeds,) validation TCP error vs truth, RMS [m]
    predicted_rms: np.ndarray  # (n_seeds,) RMS of predicted_tcp_error [m]
    chi2_ratio: np.ndarray  # (n_seeds,)
    names: list[str]


_CACHE: dict[str, MonteCarlo] = {}


def monte_carlo(setup: Setup) -> MonteCarlo:
    """Same 50 poses and tracker frame for every seed; only the noise changes."""
    if setup.name in _CACHE:
        return _CACHE[setup.name]
    rng = np.random.default_rng(100)
    q = rng.uniform(setup.limits[:, 0], setup.limits[:, 1], (N_POSES, setup.limits.shape[0]))
    q_val = rng.uniform(
        setup.limits[:, 0], setup.limits[:, 1], (N_VALIDATION, setup.limits.shape[0])
    )
    rig2base = np.array([1.8, -0.6, 0.4, 0.05, -0.08, 2.3])
    tcp = tcp_positions(setup.truth, q)
    tcp_val = tcp_positions(setup.truth, q_val)
    rows: dict[str, list] = {"x": [], "std": [], "tcp": [], "pred": [], "chi2": []}
    names: list[str] = []
    for seed in range(N_SEEDS):
        noise = np.random.default_rng(1000 + seed).normal(scale=SIGMA, size=tcp.shape)
        # the frame starts at its true value; rig.z / rig.rz take what trades with the base
        # (j1.d, j1.theta), so compare the TCP where the frame, placed as given, sees it
        model = PositionModel.build(
            setup.nominal, q, _to_frame(tcp + noise, rig2base), rig2base=rig2base, sigma=SIGMA
        )
        result = calibrate(model, free=setup.free)
        ident = result.identifiability.identifiable
        names = result.identified_names
        err = result.tcp_in_given_frame(q_val) - tcp_val
        rows["x"].append(result.x[ident])
        rows["std"].append(result.std[ident])
        rows["tcp"].append(np.sqrt(np.mean(np.sum(err**2, axis=1))))
        rows["pred"].append(
            np.sqrt(np.mean(result.predicted_tcp_error(q_val, relative_to_frame=True) ** 2))
        )
        rows["chi2"].append(result.chi2["ratio"])
    mc = MonteCarlo(
        np.array(rows["x"]),
        np.array(rows["std"]),
        np.array(rows["tcp"]),
        np.array(rows["pred"]),
        np.array(rows["chi2"]),
        names,
    )
    _CACHE[setup.name] = mc
    return mc


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_empirical_parameter_spread_matches_predicted_std_within_3_standard_errors(setup):
    # the std of a std estimate from N samples has a relative standard error 1/√(2(N−1)):
    # 5 % at N = 200 (±15 % is 3 of them), 7.1 % at N = 100
    mc = monte_carlo(setup)
    empirical = mc.x.std(axis=0, ddof=1)
    predicted = mc.std.mean(axis=0)
    ratio = empirical / predicted
    bound = 3.0 / np.sqrt(2.0 * (N_SEEDS - 1))
    pairs = zip(mc.names, ratio, strict=True)
    bad = {n: round(float(r), 3) for n, r in pairs if abs(r - 1) > bound}
    assert not bad, bad


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_identified_parameters_are_unbiased(setup):
    # the mean over seeds sits on the noise-free solution within 4 standard errors
    mc = monte_carlo(setup)
    rng = np.random.default_rng(100)
    q = rng.uniform(setup.limits[:, 0], setup.limits[:, 1], (N_POSES, setup.limits.shape[0]))
    rig2base = np.array([1.8, -0.6, 0.4, 0.05, -0.08, 2.3])
    exact = PositionModel.build(
        setup.nominal, q, _to_frame(tcp_positions(setup.truth, q), rig2base), rig2base=rig2base
    )
    clean = calibrate(exact, free=setup.free, method="lm")
    centre = clean.x[clean.identifiability.identifiable]
    standard_error = mc.std.mean(axis=0) / np.sqrt(N_SEEDS)
    assert np.all(np.abs(mc.x.mean(axis=0) - centre) < 4 * standard_error)


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_validation_tcp_error_matches_predicted_within_15_percent(setup):
    mc = monte_carlo(setup)
    ratio = mc.tcp_rms.mean() / mc.predicted_rms.mean()
    assert abs(ratio - 1.0) < 0.15, ratio
    # and the mean-square version, free of the Jensen bias of averaging an RMS
    ms_ratio = np.sqrt(np.mean(mc.tcp_rms**2) / np.mean(mc.predicted_rms**2))
    assert abs(ms_ratio - 1.0) < 0.15, ms_ratio
    # the size itself: a fraction of σ√3 = 0.087 mm for 50 tracker poses
    assert 0.005 * MM < mc.predicted_rms.mean() < 0.087 * MM


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_chi2_ratio_averages_to_one_with_correctly_stated_noise(setup):
    # SSR/σ² ~ χ²(m − r): the ratio has std √(2/134) ≈ 0.12 per seed, 0.0086 over 200
    # seeds, 0.0122 over 100; the mean within 3.5 of those (0.030 at 200)
    mc = monte_carlo(setup)
    bound = 3.5 * np.sqrt(2.0 / 134) / np.sqrt(N_SEEDS)
    assert abs(mc.chi2_ratio.mean() - 1.0) < bound, (mc.chi2_ratio.mean(), bound)


# -- robust fit with corrupted poses ---------------------------------------------------------------

N_ROBUST = 100
N_BAD = 3  # 3 % of the poses


def _corrupted_dataset(seed: int):
    setup = SETUPS[0]
    rng = np.random.default_rng(seed)
    q = rng.uniform(setup.limits[:, 0], setup.limits[:, 1], (N_ROBUST, 4))
    rig2base = np.array([-1.2, 2.1, 0.2, -0.03, 0.04, -0.9])
    tcp = tcp_positions(setup.truth, q) + rng.normal(scale=SIGMA, size=(N_ROBUST, 3))
    bad = np.sort(rng.choice(N_ROBUST, N_BAD, replace=False))
    direction = rng.normal(size=(N_BAD, 3))
    tcp[bad] += 5.0 * MM * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    points = _to_frame(tcp, rig2base)
    model = PositionModel.build(setup.nominal, q, points, rig2base=rig2base, sigma=SIGMA)
    keep = np.setdiff1d(np.arange(N_ROBUST), bad)
    without = PositionModel.build(
        setup.nominal, q[keep], points[keep], rig2base=rig2base, sigma=SIGMA
    )
    return model, without, bad


ROBUST_LOSSES = [loss for loss in LOSSES if loss != "linear"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("loss", ROBUST_LOSSES)
def test_robust_fit_flags_exactly_the_corrupted_poses(loss, method):
    model, without, bad = _corrupted_dataset(seed=200)
    result = calibrate(model, loss=loss, method=method)
    assert result.success, result.message
    np.testing.assert_array_equal(result.outlier_poses, bad)
    assert result.dof == 3 * (N_ROBUST - N_BAD) - result.identifiability.rank
    # without the outliers the residuals are the tracker's noise
    assert 0.8 * SIGMA < result.after.rms < 1.2 * SIGMA
    # a linear fit would be pulled by them: the robust values are nearer the clean ones
    clean = calibrate(without, method="lm")
    plain = calibrate(model, method=method)
    ident = result.identifiability.identifiable
    # within 1e-7 m or rad (≈1e-2 of their std) of the fit on the clean poses
    np.testing.assert_allclose(result.x[ident], clean.x[ident], rtol=0, atol=1e-7)
    assert np.max(np.abs(plain.x - clean.x)[ident]) > 1e-5  # [m, rad]: 5 mm does pull


@pytest.mark.parametrize("loss", ROBUST_LOSSES)
def test_robust_fit_with_lm_refit_equals_the_fit_without_the_outliers(loss):
    model, without, _ = _corrupted_dataset(seed=200)
    result = calibrate(model, loss=loss, method="lm")
    clean = calibrate(without, method="lm")
    np.testing.assert_array_equal(
        result.identifiability.identifiable, clean.identifiability.identifiable
    )
    np.testing.assert_allclose(result.x, clean.x, rtol=0, atol=1e-9)  # [m, rad]
    ident = result.identifiability.identifiable
    np.testing.assert_allclose(result.std[ident], clean.std[ident], rtol=1e-6)


def test_robust_fit_with_trf_refit_equals_the_fit_without_the_outliers():
    model, without, _ = _corrupted_dataset(seed=200)
    result = calibrate(model, loss="soft_l1", method="trf")
    clean = calibrate(without, method="lm")
    np.testing.assert_allclose(result.x, clean.x, rtol=0, atol=1e-9)  # [m, rad]


@pytest.mark.parametrize("loss", ROBUST_LOSSES)
def test_robust_fit_on_clean_data_flags_nothing(loss):
    _, without, _ = _corrupted_dataset(seed=201)
    result = calibrate(without, loss=loss)
    assert result.outlier_poses.size == 0
    np.testing.assert_allclose(result.x, calibrate(without).x, rtol=0, atol=1e-7)  # [m, rad]


def test_per_pose_residuals_still_show_the_flagged_poses():
    model, _, bad = _corrupted_dataset(seed=200)
    result = calibrate(model, loss="soft_l1")
    assert np.all(result.after.per_pose_rms[bad] > 1.0 * MM)
