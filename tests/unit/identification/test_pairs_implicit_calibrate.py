"""``calibrate`` of distance-all without the pair list (issue 17.3): above ``DENSE_PAIRS``
nothing of length n(n−1)/2 is returned and every statistic comes from passes over the
pairs; it equals the dense all-rows computation (the way before), the outlier rule equals
the dense rule, and a robust loss is refused above the stated size."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.identification import (
    DistanceModel,
    _outliers,
    _pairs_normal,
    _result,
    calibrate,
)
from wirecal.identification._outliers import flag_outlier_poses
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.simulation import paper_true_se4300

SIGMA = 0.05e-3  # [m]


def _data(n: int, seed: int = 4, bad=()):
    rng = np.random.default_rng(seed)
    nominal = load_robot("se4300")
    lim = nominal.limits * 0.6
    q = rng.uniform(lim[:, 0], lim[:, 1], (n, nominal.n_axes))
    points = tcp_positions(paper_true_se4300(nominal), q) + rng.normal(0, SIGMA, (n, 3))
    points[list(bad)] += [5e-3, 0.0, 0.0]
    return nominal, q, points


def _spread(n: int, seed: int = 4):
    """Poses over ±2 rad, a random truth (the well-determined case of
    test_distance_all_scale, where the two solvers stop within 1e-10 of each other)."""
    rng = np.random.default_rng(seed)
    nominal = load_robot("se4300")
    lim = nominal.limits
    q = rng.uniform(np.maximum(lim[:, 0], -2.0), np.minimum(lim[:, 1], 2.0), (n, nominal.n_axes))
    x = nominal.parameter_vector()
    truth = nominal.with_parameter_vector(x + rng.normal(0, 1e-4, x.size) * (x != 0))
    return nominal, q, tcp_positions(truth, q) + rng.normal(0, SIGMA, (n, 3))


def _implicit(monkeypatch, limit: int = 0) -> None:
    """Make every model "large": no residual list, robust refused."""
    for mod in (_result, _outliers):
        monkeypatch.setattr(mod, "DENSE_PAIRS", limit)


def _dense(model, **kw):
    """The dense all-rows path of before (the pair-sum hooks off)."""
    with pytest.MonkeyPatch.context() as m:
        m.setattr(DistanceModel, "has_normal_equations", property(lambda self: False))
        m.setattr(DistanceModel, "gram_factor", lambda self, x, free: None)
        return calibrate(model, **kw)


def test_the_implicit_result_equals_the_dense_rows_on_200_poses(monkeypatch):
    robot, q, points = _spread(200)
    model = DistanceModel.build(robot, q, points, pairs="all", sigma=SIGMA)
    ref = _dense(model)
    _implicit(monkeypatch)
    new = calibrate(model)
    m = 200 * 199 // 2
    assert new.residuals.size == 0 and new.n_rows == m and new.pair_residuals is not None
    np.testing.assert_allclose(new.x, ref.x, rtol=0, atol=1e-10)  # [m, rad]; σ ~ 1e-5
    c_new, c_ref = new.covariance, ref.covariance
    assert np.max(np.abs(c_new - c_ref) / np.sqrt(np.outer(np.diag(c_ref), np.diag(c_ref)))) < 1e-9
    r = ref.residuals
    assert new.ssr == pytest.approx(float(r @ r), rel=1e-9)
    assert new.dof == ref.dof and new.sigma_hat == pytest.approx(ref.sigma_hat, rel=1e-9)
    for key in ("statistic", "dof", "p_value", "ratio"):
        assert new.chi2[key] == pytest.approx(ref.chi2[key], rel=1e-9)
    assert new.chi2["interpretation"] == ref.chi2["interpretation"]
    assert new.observability_o1 == pytest.approx(ref.observability_o1, rel=1e-9)
    for a, b in ((new.before, ref.before), (new.after, ref.after)):
        assert a.rms == pytest.approx(b.rms, rel=1e-9)
        assert a.max_abs == pytest.approx(b.max_abs, rel=1e-9)
        # the two fits stop within 1e-10 of each other: per pose that moves ~4e-13 m
        np.testing.assert_allclose(a.per_pose_rms, b.per_pose_rms, rtol=0, atol=1e-12)
    # the summary holds what the list gave: the worst pairs, by index
    pr = new.pair_residuals
    order = np.argsort(-np.abs(r))[: len(pr.worst_residual)]
    np.testing.assert_array_equal(pr.worst, model.pairs[order])
    np.testing.assert_allclose(pr.worst_residual, r[order], rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", [(), (0,), (10,), (59,), (7, 25), (3, 31, 44)])
def test_outlier_poses_by_the_dense_rule_on_60_poses(bad, monkeypatch):
    robot, q, points = _data(60, seed=1, bad=bad)
    model = DistanceModel.build(robot, q, points, pairs="all")
    x_fit = calibrate(model.without_poses(np.isin(np.arange(60), bad))).x
    monkeypatch.setattr(_pairs_normal, "PAIRS_PER_BLOCK", 211)  # several blocks
    for x in (model.x0, x_fit):
        for k in (2.5, 4.0, 8.0):
            got = flag_outlier_poses(model, x, k)
            with monkeypatch.context() as m:  # the dense rule on the rows
                m.setattr(DistanceModel, "has_normal_equations", property(lambda self: False))
                want = flag_outlier_poses(model, x, k)
            assert got.tolist() == want.tolist(), (x is x_fit, k)
    assert flag_outlier_poses(model, x_fit, 4.0).tolist() == sorted(bad)


def test_a_robust_loss_above_the_stated_size_is_refused(monkeypatch):
    robot, q, points = _data(60)
    model = DistanceModel.build(robot, q, points, pairs="all")
    _implicit(monkeypatch, limit=1000)
    with pytest.raises(DataError, match=r"robust loss \(soft_l1\).* at most 1,000 pairs .* 1,770"):
        calibrate(model, loss="soft_l1")
