"""Issue 16.1 must-show: with tracker noise, the predicted covariance of the identified
joint-term parameters (compliance and thermal on a UR10; harmonics of order 1 and 2 and
drift on the SE4300) matches the spread of Monte-Carlo calibrations. Same poses, covariates
and frame for every seed; only the noise changes.

What "within 10 %" can mean at an affordable N. The empirical std s of N Gaussian samples
has a relative standard error SE = 1/√(2(N − 1)) (var(s²/σ²) = 2/(N − 1)). A check on every
one of k parameters at a family-wise significance of 1 % needs each within z·SE with
z = Φ⁻¹(1 − 0.005/k): 3.29 for the UR10's k = 10, 3.48 for the SE4300's k = 20. "Every
parameter within 10 %" at that significance needs 10 % ≥ 3.48·SE, N ≥ 610 per case, beyond
any budget of this suite. So the test checks, each at (at most) 1 % false-failure risk for a
correct covariance, with the bounds computed from N:

* the covariance as a whole: the pooled ratio √(mean (s/σ_pred)²) within 3·SE/√k of 1;
* every parameter: |s/σ_pred − 1| within z·SE;
* the estimates unbiased: each mean within 4 standard errors of the truth.

Seeds: the default run has N = 100 (seeds 5000…5099; SE = 7.1 %: pooled within 6.7 % for
the UR10 and 4.8 % for the SE4300, every parameter within 23 % / 25 %; ~25 s + 9 s CPU,
the UR10's compliance fits being the slow ones), 2/9 of the CPU of the full-power run;
``WIRECAL_STUDY=full`` runs N = 450 (SE = 3.34 %: pooled within 3.2 % / 2.2 %, every
parameter within 11.0 % / 11.6 %; ~110 s + 40 s CPU). A covariance wrong by a common factor
of 10 % fails the default run's pooled check (by 1.5 and 2.1 of its bounds).

Measured (N = 450, seeds 5000…5449, this file): UR10 pooled 0.995, per parameter 0.891
(j2.compliance, −3.3 SE) … 1.067 (j4.thermal); SE4300 pooled 1.007, per parameter
0.961 … 1.052: every parameter but j2.compliance within 10 %. The UR10 again on seeds
90000…90449: j2.compliance 0.962, every parameter 0.950 … 1.027 — the 0.891 was a 3.3-SE
draw, which is what a per-parameter 10 % at this N runs into.

Self-contained: the truths are built here (the nominal geometry with term values of a real
arm's size); σ = 0.02 mm per coordinate. tests/integration (slow).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm
from study_size import seeds

from wirecal.geometry import transform_from_pose
from wirecal.identification import PositionModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import parse_term_spec, tcp_positions

SIGMA = 0.02e-3  # [m]
N_POSES = 80
N_SEEDS = seeds(100, 450)  # module docstring
FRAME = np.array([1.5, -0.5, 0.2, 0.04, -0.06, 1.9])
SIZE = {"h1s": 5e-5, "h1c": 5e-5, "h2s": 3e-5, "h2c": 3e-5, "compliance": 2e-6,
        "thermal": 1.2e-5, "drift": 1.4e-9}  # fmt: skip
CASES = [("ur10", "compliance,thermal"), ("se4300", "harmonics:2,drift")]


def _to_frame(points: np.ndarray) -> np.ndarray:
    t = transform_from_pose(FRAME)
    return (points - t[:3, 3]) @ t[:3, :3]


@pytest.mark.parametrize(("name", "spec"), CASES)
def test_term_parameter_spread_matches_the_predicted_std(name, spec):
    # 20 kg rows exceed the UR10's 10 kg rating: unrated here (a covariance check, u-load)
    base = load_robot(name).replace(payload=10.0, rated_payload=None)
    terms = parse_term_spec(base, spec)
    nominal = base.replace(terms=tuple(terms.items()))
    rng = np.random.default_rng(7)
    truth = nominal.replace(
        terms=tuple((n, float(rng.normal(0, SIZE[n.split(".")[1]]))) for n in terms)
    )
    lim = nominal.limits.copy()
    lim[~np.isfinite(lim)] = np.sign(lim[~np.isfinite(lim)]) * np.pi
    q = rng.uniform(lim[:, 0], lim[:, 1], (N_POSES, nominal.n_axes))
    cov = {
        "payload": np.tile([0.0, 20.0], N_POSES // 2),
        "temperature": np.linspace(-2.0, 8.0, N_POSES),
        "time": np.arange(N_POSES) * 90.0,
    }
    tcp = tcp_positions(truth, q, covariates=cov)
    xs, stds, names = [], [], None
    for seed in range(N_SEEDS):
        noise = np.random.default_rng(5000 + seed).normal(scale=SIGMA, size=tcp.shape)
        model = PositionModel.build(
            nominal, q, _to_frame(tcp + noise), rig2base=FRAME, sigma=SIGMA
        ).with_covariates(cov)
        result = calibrate(model, fix="rig.*")
        ident = result.identifiability.identifiable
        keep = [k for k in np.flatnonzero(ident) if model.layout.names[k] in terms]
        names = [model.layout.names[k] for k in keep]
        xs.append(result.x[keep])
        stds.append(result.std[keep])
    assert names and len(names) >= 4
    empirical = np.array(xs).std(axis=0, ddof=1)
    predicted = np.sqrt(np.mean(np.array(stds) ** 2, axis=0))
    ratio = empirical / predicted
    se = 1.0 / np.sqrt(2.0 * (N_SEEDS - 1))  # relative standard error of one empirical std
    k = len(names)
    z = float(norm.isf(0.01 / (2 * k)))  # per-parameter bound, family-wise 1 %
    shown = dict(zip(names, np.round(ratio, 3), strict=True))
    pooled = float(np.sqrt(np.mean(ratio**2)))  # √(mean empirical/predicted variance)
    print(f"{name} {spec}: pooled {pooled:.4f} (SE {se:.4f}), per parameter {shown}")  # -s
    assert abs(pooled - 1) <= 3.0 * se / np.sqrt(k), (pooled, shown)
    bad = {n: r for n, r in shown.items() if abs(r - 1) > z * se}
    assert not bad, (f"bound ±{z * se:.3f}", bad, shown)
    # and the estimates are unbiased: the mean within 4 standard errors of the truth
    true = dict(truth.terms)
    mean = np.array(xs).mean(axis=0)
    z = (mean - np.array([true[n] for n in names])) / (empirical / np.sqrt(N_SEEDS))
    assert np.all(np.abs(z) < 4.0), dict(zip(names, np.round(z, 2), strict=True))
