"""Robust fits of the distance models: a bad point spoils every pair it belongs to, so the
outlier is the *pose*, found one at a time, and the final fit is on the data rebuilt without
it — also for the generalised-least-squares (whitened) distance model, whose whitened rows
mix neighbouring pairs."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.identification import DistanceModel, PositionModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.simulation import paper_true_se4300

SIGMA = 0.05e-3  # [m] per coordinate


def _data(n=40, bad=(10,), seed=0):
    nominal = load_robot("se4300")
    lim = nominal.limits * 0.6
    rng = np.random.default_rng(seed)
    q = rng.uniform(lim[:, 0], lim[:, 1], (n, 4))
    p = tcp_positions(paper_true_se4300(nominal), q) + rng.normal(0, SIGMA, (n, 3))
    p[list(bad)] += [5e-3, 0.0, 0.0]
    return nominal, q, p


@pytest.mark.parametrize(
    ("pairs", "bad"),
    [
        # an end point of a consecutive chain is seen through one distance only: a shift
        # across that pair is invisible (and harmless), so only interior points are tested
        ("consecutive", (10,)),
        ("consecutive", (7, 25)),
        ("all", (0,)),
        ("all", (10,)),
        ("all", (39,)),
        ("all", (7, 25)),
    ],
)
def test_bad_points_are_flagged_as_poses_and_fitted_out(pairs, bad):
    nominal, q, p = _data(bad=bad)
    model = DistanceModel.build(nominal, q, p, pairs)
    result = calibrate(model, loss="soft_l1")
    assert result.outlier_poses.tolist() == sorted(bad)
    drop = np.zeros(len(q), dtype=bool)
    drop[list(bad)] = True
    clean = calibrate(model.without_poses(drop), method="lm")
    # two solvers to the same minimum: where they stop (xtol 1e-14) in the weakest direction
    # (j3.alpha, std ~1 mrad) moves by ~2e-9 with the last bit of the FK's rounding
    np.testing.assert_allclose(result.x, clean.x, rtol=0, atol=1e-8)  # [m, rad]


def test_whitened_distance_model_fits_the_bad_pose_out():
    nominal, q, p = _data()
    covs = np.tile(np.eye(3) * SIGMA**2, (len(q), 1, 1))
    model = DistanceModel.build(nominal, q, p, point_covariance=covs)
    result = calibrate(model, loss="huber")
    assert result.outlier_poses.tolist() == [10]
    drop = np.zeros(len(q), dtype=bool)
    drop[10] = True
    clean = calibrate(model.without_poses(drop), method="lm")
    # with the tool free (the default) the base set is larger and less well conditioned on
    # these noisy points: the two solver paths agree to 1e-8 rather than 1e-9
    np.testing.assert_allclose(result.x, clean.x, rtol=0, atol=1e-8)  # [m, rad]
    assert result.chi2 is not None and result.chi2["ratio"] < 2.0


def test_too_many_flagged_poses_are_a_data_error():
    nominal, q, p = _data(n=12, bad=())
    model = PositionModel.build(nominal, q, p)
    with pytest.raises(DataError, match="flagged as outliers leave"):
        calibrate(model, loss="soft_l1", outlier_k=1e-6)
