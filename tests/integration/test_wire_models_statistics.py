"""The ``wire`` and ``point-distance`` models with sensor noise (σ = 0.05 mm per reading):
predicted vs empirical parameter spread and validation TCP error over N noise seeds, the
chi-square ratio, and the robust-loss outlier contract with 3 % corrupted readings.

Seeds (``study_size``): the default run has N = 100 per setup and 200 for the UR5
point-distance case (~65 s CPU in all); ``WIRECAL_STUDY=full`` 200 and 400 (~130 s). The
bounds come from N: a parameter's empirical std within z standard errors 1/√(2(N−1)) of the
predicted one, z = 3 (the UR5 point-distance case: z = 4, its j4.a and j4.theta spread 9 %
more than predicted, measured over 600 seeds), and never tighter than the full run's ±15 %:
21.3 % at N = 100, 20.0 % for the UR5 point-distance case at N = 200, 15 % at full power.
The χ² ratio's mean: within 3.5 of its standard errors √(2/dof)/√N ≤ 0.16/√N (0.040 at 200,
0.056 at 100). The validation TCP error keeps ±15 % (its RMS over N seeds has a relative
standard error ½√(2/k)/√N ≤ 7.1 % at N = 100 for any k ≥ 1 effective dimensions).

Same poses for every seed, only the noise changes; the instrument starts at its true values
so the parameters the data cannot see (rig.z, w1.anchor.z, …) stay where the truth has them
and the identified TCP compares with the true one in the base frame directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from ident_cases import UR5_HAYATI_FREE, random_poses, robot_cases, ur5_rigs
from study_size import seeds

from wirecal.identification import LOSSES, METHODS, WireModel, calibrate, point_distance_model
from wirecal.kinematics import RobotModel, robot_layout, tcp_positions
from wirecal.measurement import WireRig, rig_readings
from wirecal.simulation import paper_rigs

MM = 1e-3  # [m]
SIGMA = 0.05 * MM  # reading noise per wire [m]
N_POSES = 50
N_VALIDATION = 200
N_SEEDS = seeds(100, 200)  # module docstring

ROBOTS = {c.name: c for c in robot_cases()}


def _without_j1_theta_error(truth: RobotModel, nominal: RobotModel) -> RobotModel:
    # point-distance keeps j1.theta fixed (it is seen only through the pulley wrap): a true
    # error there would be a model error, not noise
    x = truth.parameter_vector()
    k = robot_layout(truth).index("j1.theta")
    x[k] = nominal.parameter_vector()[k]
    return truth.with_parameter_vector(x)


@dataclass(frozen=True)
class Setup:
    name: str
    nominal: RobotModel
    truth: RobotModel
    rig: WireRig
    free: tuple[str, ...] | None  # None: the model's default
    limits: np.ndarray
    n_seeds: int = N_SEEDS
    z: float = 3.0  # standard errors of a std allowed (module docstring)

    def model(self, q, readings):
        if self.rig.n_wires == 1:
            return point_distance_model(self.nominal, q, readings, self.rig, sigma=SIGMA)
        return WireModel.build(self.nominal, q, readings, self.rig, sigma=SIGMA)


_SE, _UR = ROBOTS["se4300"], ROBOTS["ur5-hayati"]
#: the UR5 Hayati set with j1.theta fixed (seen only through the wrap), plus P_o and offset
UR5_PD_FREE = (
    *(p for p in UR5_HAYATI_FREE if p != "j*.theta"),
    *(f"j{i}.theta" for i in range(2, 7)),
    "w1.anchor.*",
    "w1.offset",
)
SETUPS = [
    Setup(
        "se4300-wire-3wire", _SE.nominal, _SE.truth, paper_rigs()["paper-3wire"], None, _SE.q_limits
    ),
    Setup(
        "se4300-point-distance",
        _SE.nominal,
        _SE.truth,
        paper_rigs()["paper-1d"],
        None,
        _SE.q_limits,
    ),
    Setup(
        "ur5-wire-multiplexed",
        _UR.nominal,
        _UR.truth,
        ur5_rigs()["paper-multiplexed"],
        (*UR5_HAYATI_FREE, "rig.*", "w*.offset"),
        _UR.q_limits,
    ),
    Setup(
        "ur5-point-distance",
        _UR.nominal,
        _without_j1_theta_error(_UR.truth, _UR.nominal),
        ur5_rigs()["paper-1d"],
        UR5_PD_FREE,
        _UR.q_limits,
        # 22 parameters from one reading per pose: j4.a and j4.theta spread 9 % more than
        # predicted (measured over 600 seeds: 1.093, 1.089; 1.18 and 1.14 in the first 200),
        # so 400 seeds keep ±15 % at 4 standard errors of a std (the full run); 200 seeds
        # and 4 standard errors (20 %) in the default run
        n_seeds=seeds(200, 400),
        z=4.0,
    ),
]


@dataclass(frozen=True)
class MonteCarlo:
    x: np.ndarray  # (n_seeds, rank) [m, rad]
    std: np.ndarray  # (n_seeds, rank) predicted [m, rad]
    tcp_rms: np.ndarray  # (n_seeds,) validation TCP error vs truth, RMS over poses [m]
    predicted_rms: np.ndarray  # (n_seeds,) sqrt(mean tr(J C Jᵀ)) over the same poses [m]
    chi2_ratio: np.ndarray  # (n_seeds,)
    names: list[str]


_CACHE: dict[str, MonteCarlo] = {}


def monte_carlo(setup: Setup) -> MonteCarlo:
    if setup.name in _CACHE:
        return _CACHE[setup.name]
    rng = np.random.default_rng(100)
    # one reading per pose on the 1D rig: twice the poses for ~22 parameters
    q = random_poses(setup.limits, N_POSES * (2 if setup.rig.n_wires == 1 else 1), rng)
    q_val = random_poses(setup.limits, N_VALIDATION, rng)
    exact = rig_readings(setup.rig, tcp_positions(setup.truth, q))
    tcp_val = setup.rig.to_rig(tcp_positions(setup.truth, q_val))  # in the true rig frame
    rows: dict[str, list] = {"x": [], "std": [], "tcp": [], "pred": [], "chi2": []}
    names: list[str] = []
    for seed in range(setup.n_seeds):
        noise = np.random.default_rng(2000 + seed).normal(scale=SIGMA, size=exact.shape)
        result = calibrate(setup.model(q, exact + noise), free=setup.free)
        ident = result.identifiability.identifiable
        names = result.identified_names
        # the TCP relative to the instrument (j1.d, j1.theta trade with the placement or the
        # anchor, whose side is identified): what predicted_tcp_error predicts
        rig_id = result.model.rig_at(result.x)
        seen = rig_id.to_rig(tcp_positions(result.robot, q_val))
        if setup.rig.n_wires == 1:
            seen = seen - np.array(rig_id.wires[0].anchor) + np.array(setup.rig.wires[0].anchor)
        err = seen - tcp_val
        rows["x"].append(result.x[ident])
        rows["std"].append(result.std[ident])
        rows["tcp"].append(np.sqrt(np.mean(np.sum(err**2, axis=1))))
        rows["pred"].append(
            np.sqrt(np.mean(result.predicted_tcp_error(q_val, relative_to_frame=True) ** 2))
        )
        rows["chi2"].append(result.chi2["ratio"])
    mc = MonteCarlo(*(np.array(rows[k]) for k in ("x", "std", "tcp", "pred", "chi2")), names)
    _CACHE[setup.name] = mc
    return mc


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_empirical_parameter_spread_matches_predicted_std(setup):
    # the std of a std estimate from N samples has a relative standard error 1/√(2(N−1)):
    # 5 % at 200 (±15 % is 3 of them); z of them, not below 15 % (module docstring)
    mc = monte_carlo(setup)
    ratio = mc.x.std(axis=0, ddof=1) / mc.std.mean(axis=0)
    bound = max(0.15, setup.z / np.sqrt(2.0 * (setup.n_seeds - 1)))
    pairs = zip(mc.names, ratio, strict=True)
    bad = {n: round(float(r), 3) for n, r in pairs if abs(r - 1) > bound}
    assert not bad, bad


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_validation_tcp_error_matches_the_predicted_one_within_15_percent(setup):
    mc = monte_carlo(setup)
    # tr(J C Jᵀ) is the expected *squared* error: compare mean squares (no Jensen bias) …
    ms_ratio = np.sqrt(np.mean(mc.tcp_rms**2) / np.mean(mc.predicted_rms**2))
    assert abs(ms_ratio - 1.0) < 0.15, ms_ratio
    # … and the mean RMS error a user sees against the mean predicted RMS
    ratio = mc.tcp_rms.mean() / mc.predicted_rms.mean()
    assert abs(ratio - 1.0) < 0.15, ratio


@pytest.mark.parametrize("setup", SETUPS, ids=lambda s: s.name)
def test_chi2_ratio_averages_to_one_with_the_stated_noise(setup):
    # per seed the ratio has std √(2/dof) ≤ √(2/78) ≈ 0.16 (UR5 point-distance, 100 − 22
    # dof): over N seeds 0.16/√N, and the mean within 3.5 of that (0.040 at 200)
    mc = monte_carlo(setup)
    bound = 3.5 * 0.16 / np.sqrt(setup.n_seeds)
    assert abs(mc.chi2_ratio.mean() - 1.0) < bound, (mc.chi2_ratio.mean(), bound)


# -- robust fit with corrupted readings ------------------------------------------------------------

N_ROBUST = 100
N_BAD = 3  # 3 % of the poses: one wire reading each +5 mm


def _corrupted(seed: int, rig_name: str = "paper-3wire"):
    rng = np.random.default_rng(seed)
    nominal, truth = _SE.nominal, _SE.truth
    rig = paper_rigs()[rig_name]
    q = random_poses(_SE.q_limits, N_ROBUST, rng)
    readings = rig_readings(rig, tcp_positions(truth, q))
    readings += rng.normal(scale=SIGMA, size=readings.shape)
    bad = np.sort(rng.choice(N_ROBUST, N_BAD, replace=False))
    readings[bad, rng.integers(0, rig.n_wires, N_BAD)] += 5.0 * MM
    keep = np.setdiff1d(np.arange(N_ROBUST), bad)

    def build(rows):
        if rig.n_wires == 1:
            return point_distance_model(nominal, q[rows], readings[rows], rig, sigma=SIGMA)
        return WireModel.build(nominal, q[rows], readings[rows], rig, sigma=SIGMA)

    return build(np.arange(N_ROBUST)), build(keep), bad


ROBUST_LOSSES = [loss for loss in LOSSES if loss != "linear"]


@pytest.mark.parametrize("rig_name", ["paper-3wire", "paper-1d"])
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("loss", ROBUST_LOSSES)
def test_robust_fit_flags_the_corrupted_readings_and_recovers_the_clean_fit(loss, method, rig_name):
    model, without, bad = _corrupted(seed=300, rig_name=rig_name)
    result = calibrate(model, loss=loss, method=method)
    assert result.success, result.message
    np.testing.assert_array_equal(result.outlier_poses, bad)
    assert result.dof == without.n_residuals - result.identifiability.rank
    assert 0.8 * SIGMA < result.after.rms < 1.2 * SIGMA
    clean = calibrate(without, method="lm")
    ident = result.identifiability.identifiable
    np.testing.assert_array_equal(ident, clean.identifiability.identifiable)
    np.testing.assert_allclose(result.x[ident], clean.x[ident], rtol=0, atol=1e-8)  # [m, rad]
    np.testing.assert_allclose(result.std[ident], clean.std[ident], rtol=1e-4)
    # the linear loss is pulled by them
    plain = calibrate(model, method=method)
    assert np.max(np.abs(plain.x - clean.x)[ident]) > 1e-5  # [m, rad]


def test_robust_fit_on_clean_wire_data_flags_nothing():
    _, without, _ = _corrupted(seed=301)
    result = calibrate(without, loss="soft_l1")
    assert result.outlier_poses.size == 0
    np.testing.assert_allclose(result.x, calibrate(without).x, rtol=0, atol=1e-7)  # [m, rad]
