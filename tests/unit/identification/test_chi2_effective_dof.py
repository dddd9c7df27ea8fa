"""The χ² test of fits whose residuals share errors (distance-all): SSR/σ² ≈ c·χ²_ν with
ν = (tr Q)²/tr Q², Q = Gᵀ P G (``_chi2``). tr Q and tr Q² from the pair sums (no rows;
compiled tiles and numpy alike) and from the dense noise map equal the brute-force 3n × 3n
Q to 1e-9, weighted and unweighted; independent rows keep ν = m − rank."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats

import wirecal.identification._pairs_normal as pn
from wirecal.identification import DistanceModel, PositionModel, calibrate, chi2_test
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions

SIGMA = 0.05e-3  # [m]


def _case(n: int, seed: int, weighted: bool):
    """SE4300 points of a perturbed truth, noise as stated (anisotropic when weighted)."""
    rng = np.random.default_rng(seed)
    robot = load_robot("se4300")
    lim = robot.limits
    q = rng.uniform(np.maximum(lim[:, 0], -2.0), np.minimum(lim[:, 1], 2.0), (n, robot.n_axes))
    x = robot.parameter_vector()
    truth = robot.with_parameter_vector(x + rng.normal(0, 1e-4, x.size) * (x != 0))
    cov = None
    e = rng.normal(0, SIGMA, (n, 3))
    if weighted:
        a = rng.normal(0, 1, (n, 3, 3)) * SIGMA
        cov = a @ np.swapaxes(a, 1, 2) + np.eye(3) * SIGMA**2
        e = np.einsum("nab,nb->na", np.linalg.cholesky(cov), rng.normal(0, 1, (n, 3)))
    return robot, q, tcp_positions(truth, q) + e, cov


def _brute(model: DistanceModel, result) -> tuple[float, float]:
    """tr Q and tr Q² from the dense noise map G (m × 3n) and Jacobian at the result."""
    cols = np.flatnonzero(result.identifiability.identifiable)
    g = model.noise_map(result.x).toarray()
    u, s, _ = np.linalg.svd(model.jacobian(result.x)[:, cols], full_matrices=False)
    u = u[:, s > 1e-10 * s[0]]
    gu = g.T @ u
    q = g.T @ g - gu @ gu.T
    return float(np.trace(q)), float(np.sum(q * q))


def _dense(model: DistanceModel, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(DistanceModel, "has_normal_equations", property(lambda self: False))
        m.setattr(DistanceModel, "gram_factor", lambda self, x, free: None)
        return calibrate(model)


@pytest.mark.parametrize("weighted", [False, True])
def test_effective_dof_of_the_pair_sums_equals_the_dense_3n_computation(weighted, monkeypatch):
    robot, q, points, cov = _case(40, 3, weighted)
    sigma = SIGMA * (2.0 if weighted else 1.0)  # the covariances' mean distance σ ~ 2σ
    model = DistanceModel.build(robot, q, points, "all", sigma, cov)
    tq, tq2 = _brute(model, res := calibrate(model))
    for c in (res.chi2, _dense(model, monkeypatch).chi2):
        assert c is not None and c["effective"]
        assert c["expected"] == pytest.approx(tq, rel=1e-9)
        assert c["dof"] == pytest.approx(tq**2 / tq2, rel=1e-9)
    with monkeypatch.context() as m:  # the compiled tiles (numba) when installed
        m.setattr(pn, "COMPILED_FROM", 0)
        c = calibrate(model).chi2
    assert c is not None and c["dof"] == pytest.approx(tq**2 / tq2, rel=1e-9)
    # all pairs of n = 40 points: ν ≈ 3n/4 ≪ tr Q ≈ n(n−1)/2 (the old test's dof)
    assert 15 < c["dof"] < 0.1 * c["expected"]


def test_p_value_is_that_of_the_scaled_chi2():
    """SSR/σ² = c χ²_ν with c = tr Q²/tr Q: p = P(χ²_ν > SSR/(σ² c))."""
    tq, tq2, stat = 1000.0, 20000.0, 1150.0
    c = chi2_test(stat * 1e-6, 1e-3, tq, tq2)
    assert c["dof"] == pytest.approx(50.0)
    assert c["ratio"] == pytest.approx(1.15)
    assert c["p_value"] == pytest.approx(scipy.stats.chi2.sf(stat / 20.0, 50.0), rel=1e-12)
    # on tr Q dof the same ratio of 1.15 was p < 1e-3: "unmodelled errors remain"
    assert scipy.stats.chi2.sf(stat, tq) < 1e-3 < c["p_value"]
    assert "consistent" in c["interpretation"]


def test_independent_rows_keep_m_minus_rank():
    robot, q, points, _ = _case(30, 5, False)
    model = PositionModel.build(robot, q, points, sigma=SIGMA)
    res = calibrate(model)
    c = res.chi2
    assert c is not None and not c["effective"]
    assert c["dof"] == c["expected"] == res.dof == 3 * 30 - res.identifiability.rank


def test_bounded_trace_of_many_pairs_brackets_the_exact_one(monkeypatch):
    """Above EXACT_GRAM_PAIRS tr Q² is the upper bound |S|² − |T|²: ν at most the exact
    one, by < 3/ν relative (here 80 poses: measured 1.7 %), and the Gershgorin lower bound
    brackets the exact tr Q²."""
    import wirecal.identification._covariance as cv
    import wirecal.identification._pairs_fit as pf

    robot, q, points, _ = _case(80, 7, False)
    model = DistanceModel.build(robot, q, points, "all", SIGMA)
    exact = calibrate(model).chi2
    seen = []
    bounds = cv.trace_q2_bounds

    def spy(*args):
        seen.append(bounds(*args))
        return seen[-1]

    monkeypatch.setattr(pf, "EXACT_GRAM_PAIRS", 0)
    monkeypatch.setattr(cv, "trace_q2_bounds", spy)
    approx = calibrate(model).chi2
    assert exact is not None and approx is not None and len(seen) == 1
    assert approx["expected"] == pytest.approx(exact["expected"], rel=1e-12)
    nu, nu_a, tq = exact["dof"], approx["dof"], exact["expected"]
    assert nu * (1 - 3.0 / nu) < nu_a <= nu
    lo, hi = seen[0]
    assert lo <= tq**2 / nu <= hi * (1 + 1e-12)
    assert hi == pytest.approx(tq**2 / nu_a, rel=1e-12)
