"""Distances share their points: consecutive distances share one, all pairs share every
point N − 1 times. The reported covariance (sandwich form over the pair map) must still
predict the scatter of the estimates and the validation error — checked by Monte-Carlo."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal.evaluation import predicted_rms_error
from wirecal.geometry import fit_rigid_transform
from wirecal.identification import DistanceModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.simulation import paper_true_se4300


@pytest.mark.parametrize("pairs", ["consecutive", "all"])
def test_distance_models_report_the_scatter_they_have(pairs):
    nominal = load_robot("se4300")
    truth = paper_true_se4300(nominal)
    rng = np.random.default_rng(0)
    lim = nominal.limits * 0.6
    q = rng.uniform(lim[:, 0], lim[:, 1], (40, 4))
    q_val = rng.uniform(lim[:, 0], lim[:, 1], (100, 4))
    p, p_val = tcp_positions(truth, q), tcp_positions(truth, q_val)
    sigma = 0.1e-3  # [m] per measured coordinate
    estimates, reported, achieved, predicted = [], [], [], []
    for seed in range(60):
        noisy = p + np.random.default_rng(seed).normal(0.0, sigma, p.shape)
        res = calibrate(DistanceModel.build(nominal, q, noisy, pairs, sigma=sigma))
        ident = res.identifiability.identifiable
        estimates.append(res.x[ident])
        reported.append(res.std[ident])
        cal = tcp_positions(res.robot, q_val)
        achieved.append(np.sqrt(np.mean(fit_rigid_transform(p_val, cal).residuals ** 2)))
        jp, cov = res.robot_covariance(q_val)
        predicted.append(predicted_rms_error(jp, cov, cal, registered=True))
    ratio_std = np.std(estimates, axis=0, ddof=1) / np.mean(reported, axis=0)
    ratio_err = np.sqrt(np.mean(np.square(achieved))) / np.sqrt(np.mean(np.square(predicted)))
    print(pairs, "std ratios", np.round(ratio_std, 2), "error ratio", round(ratio_err, 3))
    assert np.median(ratio_std) == pytest.approx(1.0, abs=0.15)
    assert ratio_err == pytest.approx(1.0, abs=0.15)
    # the chi-square test uses the effective dof tr(P D Dᵀ): its ratio is ≈ 1 on true noise
    assert res.chi2["ratio"] == pytest.approx(1.0, abs=0.5)
