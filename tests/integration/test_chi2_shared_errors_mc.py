"""Monte Carlo of the χ² test of distance fits whose residuals share the points' errors
(point noise as stated, SE4300): all pairs of 80 poses and the consecutive pairs of 200
poses, 120 / 100 seeds (~4 + 3 s CPU; ``WIRECAL_STUDY=full``: 400 / 300, ~12 + 9 s, the
counts of docs/identification.md). With the effective dof ν = (tr Q)²/tr Q² the
p-values are uniform (each tail's 5 % within its binomial 99 % band) and the ratio
SSR/(σ² tr Q) spreads by √(2/ν): its sample std of N draws has a relative error of
1/√(2(N − 1)), accepted within 2.6× that plus 2 % (the moment match). The old test, χ² on
tr Q dof, called ~40 % (all pairs) and ~15 % (consecutive) of these noise-only fits
"p < 0.05" and predicted a spread 6× (1.6×) too small."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats
from study_size import seeds as study_seeds

from wirecal.identification import DistanceModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions

SIGMA = 0.05e-3  # [m]


@pytest.mark.parametrize(
    ("pairs", "n_poses", "seeds", "nu_share", "old_factor"),
    [
        ("all", 80, study_seeds(120, 400), 0.05, 4.0),
        ("consecutive", 200, study_seeds(100, 300), 0.6, 1.3),
    ],
)
def test_p_values_of_noise_only_distance_fits_are_uniform(
    pairs, n_poses, seeds, nu_share, old_factor
):
    robot = load_robot("se4300")
    lim = robot.limits
    rng = np.random.default_rng(0)
    lo_q, hi_q = np.maximum(lim[:, 0], -2.0), np.minimum(lim[:, 1], 2.0)
    q = rng.uniform(lo_q, hi_q, (n_poses, robot.n_axes))
    x = robot.parameter_vector()
    truth = robot.with_parameter_vector(x + rng.normal(0, 1e-4, x.size) * (x != 0))
    clean = tcp_positions(truth, q)
    p, ratio, old, nu, expected = [], [], [], [], []
    for seed in range(seeds):
        noise = np.random.default_rng(1000 + seed).normal(0, SIGMA, (n_poses, 3))
        c = calibrate(DistanceModel.build(robot, q, clean + noise, pairs, SIGMA)).chi2
        assert c is not None and c["effective"]
        p.append(c["p_value"])
        ratio.append(c["ratio"])
        nu.append(c["dof"])
        expected.append(c["expected"])
        old.append(scipy.stats.chi2.sf(c["statistic"], c["expected"]))
    p_a, ratio_a, old_a = np.array(p), np.array(ratio), np.array(old)
    lo, hi = scipy.stats.binom.ppf([0.005, 0.995], seeds, 0.05) / seeds
    assert lo <= np.mean(p_a < 0.05) <= hi
    assert lo <= np.mean(p_a > 0.95) <= hi
    assert scipy.stats.kstest(p_a, "uniform").pvalue > 1e-3
    # the ratio: mean 1, spread √(2/ν)
    nu_mean, tr_q = float(np.mean(nu)), float(np.mean(expected))
    assert 100 < nu_mean < nu_share * tr_q
    assert abs(np.mean(ratio_a) - 1.0) < 3.0 * np.sqrt(2.0 / nu_mean / seeds)
    spread_tol = 2.6 / np.sqrt(2.0 * (seeds - 1)) + 0.02
    assert abs(np.std(ratio_a, ddof=1) / np.sqrt(2.0 / nu_mean) - 1.0) < spread_tol
    # the old dof fails the same draws
    assert np.mean(old_a < 0.05) > hi * (2.0 if pairs == "all" else 1.0)
    assert np.std(ratio_a, ddof=1) > old_factor * np.sqrt(2.0 / tr_q)


def test_a_large_distance_all_fit_at_ratio_one_is_not_p_zero():
    """3,000 poses (4.5·10⁶ pairs: tr Q² by the bound, no extra pass), noise only: ν ≈
    2.3 n effective dof is printed, and the p-value is an ordinary one; the old test (χ²
    on tr Q ≈ 9·10⁶ dof) put the same ratio 10σ or more out (p < 10⁻³ either side)."""
    from wirecal.identification import chi2_line

    n = 3000
    robot = load_robot("se4300")
    lim = robot.limits
    rng = np.random.default_rng(11)
    q = rng.uniform(np.maximum(lim[:, 0], -2.0), np.minimum(lim[:, 1], 2.0), (n, robot.n_axes))
    points = tcp_positions(robot, q) + rng.normal(0, SIGMA, (n, 3))
    c = calibrate(DistanceModel.build(robot, q, points, "all", SIGMA)).chi2
    assert c is not None and c["effective"]
    assert 2.0 * n < c["dof"] < 2.6 * n
    assert abs(c["ratio"] - 1.0) < 3.0 * np.sqrt(2.0 / c["dof"])
    assert 1e-3 < c["p_value"] < 1 - 1e-3 and "consistent" in c["interpretation"]
    old = scipy.stats.chi2.sf(c["statistic"], c["expected"])
    assert old < 1e-3 or old > 1 - 1e-3
    assert f"ν = {c['dof']:,.0f} effective dof" in chi2_line(c)
