"""The ball-bar's parameter covariance against Monte-Carlo: N noise seeds on the same 100
SE4300 poses (σ = 10 µm per reading), each fitted by ``calibrate``; the spread of every
identified parameter (robot, pivot, offset) matches the predicted standard deviation within
three of its standard errors, and the whole covariance matches as a mean Mahalanobis square
per dimension within 10 %.

Tolerances: the std of a std estimated from n samples has a relative standard error
SE = 1/√(2(n−1)); each of the 15 parameters must be within 3·SE. ``tr(C⁻¹ Ĉ)/p`` has a
relative spread of √(2/(n p)) (p = 15): 10 % is 3.4 of it at n = 150, 5.5 at n = 400.
Seeds: the default run has n = 150 (SE = 5.8 %: every parameter within 17 %, the whole
within 10 %; ~11 s CPU); ``WIRECAL_STUDY=full`` runs n = 400 (SE = 3.5 %:
every parameter within 10.6 %, the claim "within 10 %" of the ball-bar issue; ~28 s CPU).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from study_size import seeds

from wirecal.identification import WireModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import robot_layout, tcp_positions
from wirecal.measurement import BallBar

pytestmark = pytest.mark.slow

SIGMA = 10e-6  # reading noise [m]
N_POSES = 100
N_SEEDS = seeds(150, 400)  # module docstring
TOL = 0.10  # the whole covariance, per dimension
TOL_PARAM = 3.0 / np.sqrt(2.0 * (N_SEEDS - 1))  # each parameter's std: 3 standard errors

NOMINAL = load_robot("se4300")
BAR = BallBar("ballbar", pivot=(1.5, 0.0, 0.0), reading_range=(0.3, 3.0))


@cache
def monte_carlo():
    rng = np.random.default_rng(300)
    q = rng.uniform(NOMINAL.limits[:, 0], NOMINAL.limits[:, 1], (4 * N_POSES, NOMINAL.n_axes))
    q = q[BAR.measurable(tcp_positions(NOMINAL, q))][:N_POSES]
    # a truth off nominal that the model reaches exactly: 1 mm / 1 mrad on the robot
    # parameters the ball-bar identifies (found on nominal readings), 1-2 mm on the pivot
    nominal_fit = calibrate(
        WireModel.build(NOMINAL, q, BAR.readings(tcp_positions(NOMINAL, q)), BAR)
    )
    layout = robot_layout(NOMINAL)
    moved = [layout.index(n) for n in nominal_fit.identified_names if n in layout]
    x = NOMINAL.parameter_vector()
    x[moved] += rng.normal(size=len(moved)) * 1e-3
    truth = NOMINAL.with_parameter_vector(x)
    true_bar = BAR.with_parameters(BAR.parameter_values() + np.array([1e-3, -1e-3, 2e-3, 0, 0]))
    exact = true_bar.readings(tcp_positions(truth, q))
    xs, stds, covs, names = [], [], [], None
    for seed in range(N_SEEDS):
        noise = np.random.default_rng(5000 + seed).normal(scale=SIGMA, size=exact.shape)
        model = WireModel.build(NOMINAL, q, exact + noise, BAR, sigma=SIGMA)
        result = calibrate(model, free=names)
        assert result.success, result.message
        ident = result.identifiability.identifiable
        if names is None:
            names = list(result.identified_names)
        assert list(result.identified_names) == names  # the same base set every seed
        xs.append(result.x[ident])
        stds.append(result.std[ident])
        covs.append(result.covariance)
    return np.array(xs), np.array(stds), np.array(covs), names


def test_ballbar_parameter_spread_matches_the_predicted_std_within_three_standard_errors():
    xs, stds, _, names = monte_carlo()
    assert len(names) == 15 and {"bar.pivot.x", "bar.pivot.y", "bar.pivot.z"} <= set(names)
    ratio = xs.std(axis=0, ddof=1) / stds.mean(axis=0)
    bad = {
        n: round(float(r), 3) for n, r in zip(names, ratio, strict=True) if abs(r - 1) > TOL_PARAM
    }
    assert not bad, bad


def test_ballbar_covariance_matches_monte_carlo_as_a_whole():
    xs, _, covs, _ = monte_carlo()
    predicted = covs.mean(axis=0)
    empirical = np.cov(xs, rowvar=False)
    per_dim = np.trace(np.linalg.solve(predicted, empirical)) / xs.shape[1]
    assert abs(per_dim - 1.0) < TOL, per_dim
