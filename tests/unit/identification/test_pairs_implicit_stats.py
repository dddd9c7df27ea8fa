"""distance-all without its pair list (issue 17.3, the storage side): the block passes of
``_pairs_stats`` against the dense rows they replace, computed here directly from
``model.residuals``/``model.pairs`` (which the model still forms on demand when small)."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.identification import DistanceModel, _pairs_normal, _pairs_stats
from wirecal.identification._pairs_stats import _median, pair_residual_pass
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions

SIGMA = 0.05e-3  # [m]


def _data(n: int, seed: int = 3, anisotropic: bool = False):
    rng = np.random.default_rng(seed)
    nominal = load_robot("se4300")
    lim = nominal.limits
    q = rng.uniform(np.maximum(lim[:, 0], -2.0), np.minimum(lim[:, 1], 2.0), (n, nominal.n_axes))
    x = nominal.parameter_vector()
    truth = nominal.with_parameter_vector(x + rng.normal(0, 1e-4, x.size) * (x != 0))
    points = tcp_positions(truth, q) + rng.normal(0, SIGMA, (n, 3))
    cov = None
    if anisotropic:
        a = rng.normal(0, 1, (n, 3, 3)) * SIGMA
        cov = a @ np.swapaxes(a, 1, 2) + np.eye(3) * SIGMA**2
    return nominal, q, points, cov


def test_the_model_stores_nothing_of_the_pair_count():
    """Before, the model held pairs (m, 2), measured (m,), row_pose (m,) and pair_weights
    (m,): 1.6 GB at 10⁴ poses. Now every array it holds is per pose."""
    robot, q, points, cov = _data(400, anisotropic=True)
    model = DistanceModel.build(robot, q, points, pairs="all", point_covariance=cov)
    m = 400 * 399 // 2
    assert model.n_residuals == m
    sizes = {k: v.size for k, v in vars(model).items() if isinstance(v, np.ndarray) and k != "q"}
    assert max(sizes.values()) <= 400 * 9, sizes
    # the rows are still there on demand, in the dense order (i < j, row-major: row 399
    # is pair (1, 2))
    pairs = model.pairs
    assert pairs.shape == (m, 2) and tuple(pairs[0]) == (0, 1) and tuple(pairs[-1]) == (398, 399)
    assert model.measured[399] == pytest.approx(np.linalg.norm(points[2] - points[1]), rel=1e-15)
    # the weights are as before: √(mean var / var), mean var over all pairs
    u = points[pairs[:, 1]] - points[pairs[:, 0]]
    u /= np.linalg.norm(u, axis=1)[:, None]
    var = np.einsum("mi,mij,mj->m", u, cov[pairs[:, 0]] + cov[pairs[:, 1]], u)
    np.testing.assert_allclose(model.pair_weights, np.sqrt(var.mean() / var), rtol=1e-12)
    assert model.sigma == pytest.approx(np.sqrt(var.mean()), rel=1e-12)


def test_the_same_point_twice_is_refused_by_the_build_pass():
    robot, q, points, _ = _data(30)
    points[17] = points[4]
    with pytest.raises(DataError, match="poses 5 and 18 are at the same point"):
        DistanceModel.build(robot, q, points, pairs="all")


@pytest.mark.parametrize("weighted", [False, True])
def test_residual_pass_equals_the_dense_rows(weighted, monkeypatch):
    monkeypatch.setattr(_pairs_normal, "PAIRS_PER_BLOCK", 97)  # many blocks of a few rows
    robot, q, points, cov = _data(70, anisotropic=weighted)
    model = DistanceModel.build(robot, q, points, pairs="all", point_covariance=cov)
    x = model.x0 + np.random.default_rng(2).normal(0, 1e-4, model.x0.size) * (model.x0 != 0)
    got_0, got = pair_residual_pass(
        [model.model_points(model.x0), model.model_points(x)], points, model._point_cov(), 5
    )
    # each residual is a difference of two ~1 m distances, each rounded to ~2e-16 m by
    # cdist here and by the dense norms there: relative 1e-9 of r² is the rounding of a
    # residual of ~1e-6 m, and the noise residuals are ~1e-4 m
    for xv, s in ((model.x0, got_0), (x, got)):
        r = model.residuals(xv)  # the dense rows (weighted when the model is)
        pairs = model.pairs
        assert s.n_pairs == r.size
        assert s.ssr == pytest.approx(float(r @ r), rel=1e-9)
        assert s.max_abs == pytest.approx(float(np.abs(r).max()), rel=1e-9)
        by_j = np.bincount(pairs[:, 1], weights=r**2, minlength=70)
        np.testing.assert_allclose(s.per_pose_ssr, by_j, rtol=1e-9)
        with np.errstate(invalid="ignore", divide="ignore"):
            dense_pp = np.sqrt(by_j / np.bincount(pairs[:, 1], minlength=70))
        np.testing.assert_allclose(s.per_pose_rms, dense_pp, rtol=1e-9)  # nan at pose 0 too
        inv = by_j + np.bincount(pairs[:, 0], weights=r**2, minlength=70)
        np.testing.assert_allclose(s.involved_ssr, inv, rtol=1e-9)
        mx = np.zeros(70)
        np.maximum.at(mx, pairs[:, 0], np.abs(r))
        np.maximum.at(mx, pairs[:, 1], np.abs(r))
        np.testing.assert_allclose(s.involved_max, mx, rtol=1e-9)
        order = np.argsort(-np.abs(r))[:5]
        np.testing.assert_array_equal(s.worst, pairs[order])
        np.testing.assert_allclose(s.worst_residual, r[order], rtol=0, atol=1e-14)


@pytest.mark.parametrize("m", [1, 2, 999, 1000, 50_001])
def test_median_by_histogram_passes_is_exact(m, monkeypatch):
    """The MAD of the outlier rule needs the median of all m raw residuals; the passes give
    np.median exactly, also with ties and when the histogram must narrow (small limit)."""
    monkeypatch.setattr(_pairs_stats, "_COLLECT", 100)
    rng = np.random.default_rng(m)
    v = np.concatenate([rng.normal(0, 1e-4, m - m // 10), np.full(m // 10, 2.5e-5)])
    v[: m // 50] += 5e-3  # outliers far out: the central bins hold most values
    blocks = np.array_split(v, 7)

    def it():
        return iter(blocks)

    assert _median(it, m) == np.median(v)


def test_isotropic_covariances_take_the_short_path_with_the_same_weights(monkeypatch):
    """Tracker points (c_i I, uneven counts): var = c_i + c_j without unit vectors, equal to
    the general quadratic form (and to the dense weights)."""
    robot, q, points, _ = _data(50, seed=8)
    c = np.random.default_rng(8).uniform(0.5, 2.0, 50) * SIGMA**2
    cov = c[:, None, None] * np.eye(3)
    model = DistanceModel.build(robot, q, points, pairs="all", point_covariance=cov)
    mean_var = 2 * c.mean()  # Σ_{i<j} (c_i + c_j) / m: each c_i in n − 1 of the m pairs
    assert model.sigma == pytest.approx(np.sqrt(mean_var), rel=1e-12)
    pc = model._point_cov()
    assert _pairs_stats._isotropic(pc) is not None  # the model's own factors stay exact c I
    fast = pair_residual_pass([model.model_points(model.x0)], points, pc)[0]
    monkeypatch.setattr(_pairs_stats, "_isotropic", lambda cov: None)
    general = pair_residual_pass([model.model_points(model.x0)], points, pc)[0]
    r = model.residuals(model.x0)
    assert fast.ssr == pytest.approx(general.ssr, rel=1e-12)
    assert fast.ssr == pytest.approx(float(r @ r), rel=1e-9)
