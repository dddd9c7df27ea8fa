"""The pose model's parameter covariance against Monte-Carlo: N_SEEDS noise seeds (σ = 10 µm
per coordinate, σ_θ = 20 µrad per orientation component) on the same 40 UR10 poses, each
fitted by ``calibrate``; the spread of every identified parameter matches the predicted
standard deviation, and the whole covariance as a mean Mahalanobis square per dimension
within 10 %.

Tolerances: the std of a std from n samples has a relative standard error 1/√(2(n−1));
each parameter must be within TOL_PARAM: 10 % at the full-power n = 300 (SE 4.1 %: 2.4 of
them; ``WIRECAL_STUDY=full``, ~25 s CPU), and 3 of them at the default run's n = 120
(SE 6.5 %: 19.4 %, ~10 s CPU). tr(C⁻¹ Ĉ)/p spreads by √(2/(n p)) (p ≈ 30: 1.5 % at 300,
2.4 % at 120), so its 10 % is more than four of it at either count.
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "unit" / "identification"))
from pose_cases import (
    ANGULAR_SIGMA,
    NOMINAL,
    SIGMA,
    START_SYSTEM,
    TRUE_SYSTEM,
    measured,
    poses,
    truth,
)
from study_size import seeds

from wirecal.identification import PoseModel, calibrate
from wirecal.measurement._pose_system import rotation_from_vector

pytestmark = pytest.mark.slow

N_POSES = 40
N_SEEDS = seeds(120, 300)  # module docstring
TOL = 0.10  # the whole covariance, per dimension
#: each parameter's std: 10 % at full power (2.4 standard errors), else 3 standard errors
TOL_PARAM = max(TOL, 3.0 / np.sqrt(2.0 * (N_SEEDS - 1)))


@cache
def monte_carlo():
    q = poses(N_POSES, seed=11)
    pts, rot = measured(truth(), q)
    xs, stds, covs, names = [], [], [], None
    for seed in range(N_SEEDS):
        rng = np.random.default_rng(7000 + seed)
        p = pts + rng.normal(scale=SIGMA, size=pts.shape)
        r = rotation_from_vector(rng.normal(scale=ANGULAR_SIGMA, size=(N_POSES, 3))) @ rot
        model = PoseModel.build(
            NOMINAL, q, p, r, START_SYSTEM.frame2base, START_SYSTEM.probe,
            sigma=SIGMA, angular_sigma=ANGULAR_SIGMA,
        )  # fmt: skip
        result = calibrate(model, free=names)
        assert result.success, result.message
        ident = result.identifiability.identifiable
        if names is None:
            names = list(result.identified_names)
        assert list(result.identified_names) == names
        xs.append(result.x[ident])
        stds.append(result.std[ident])
        covs.append(result.covariance)
    return np.array(xs), np.array(stds), np.array(covs), names


def test_pose_parameter_spread_matches_the_predicted_std():
    xs, stds, _, names = monte_carlo()
    assert {"probe.rx", "probe.ry", "rig.x"} <= set(names)
    ratio = xs.std(axis=0, ddof=1) / stds.mean(axis=0)
    bad = {
        n: round(float(r), 3) for n, r in zip(names, ratio, strict=True) if abs(r - 1) > TOL_PARAM
    }
    assert not bad, bad


def test_pose_covariance_matches_monte_carlo_as_a_whole():
    xs, _, covs, _ = monte_carlo()
    empirical = np.cov(xs, rowvar=False)
    per_dim = np.trace(np.linalg.solve(covs.mean(axis=0), empirical)) / xs.shape[1]
    assert abs(per_dim - 1.0) < TOL, per_dim
    assert TRUE_SYSTEM.sigma == SIGMA  # the truth's stated noise is the one simulated
