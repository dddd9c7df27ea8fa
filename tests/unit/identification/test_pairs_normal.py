"""distance-all at scale (issue 17.3): the pair sums streamed over blocks of the upper
triangle, the fit on them and the identifiability factor from JᵀJ give what the dense
n(n−1)/2-row Jacobian gives (the way before, switched back on here), to 1e-9 relative:
parameters, covariance, rank, base set, singular values, weak directions, residual RMS."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import wirecal.identification._pairs_normal as pn
from wirecal.identification import DistanceModel, analyse_identifiability, calibrate, free_mask
from wirecal.identification._fit import FitSettings, fit_columns
from wirecal.identification._identifiability import parameter_units
from wirecal.identification._models import DH_PATTERNS, TOOL_PATTERNS
from wirecal.io import load_robot
from wirecal.kinematics import parameter_jacobian, tcp_positions

SIGMA = 0.05e-3  # [m]


def _case(n: int, span: float, seed: int = 4, anisotropic: bool = False):
    """SE4300 with a perturbed truth; joints drawn in ±span rad (a small span leaves a
    weakly determined direction)."""
    rng = np.random.default_rng(seed)
    nominal = load_robot("se4300")
    lim = nominal.limits
    lo, hi = np.maximum(lim[:, 0], -span), np.minimum(lim[:, 1], span)
    q = rng.uniform(lo, hi, (n, nominal.n_axes))
    x = nominal.parameter_vector()
    truth = nominal.with_parameter_vector(x + rng.normal(0, 1e-4, x.size) * (x != 0))
    points = tcp_positions(truth, q) + rng.normal(0, SIGMA, (n, 3))
    cov = None
    if anisotropic:
        a = rng.normal(0, 1, (n, 3, 3)) * SIGMA
        cov = a @ np.swapaxes(a, 1, 2) + np.eye(3) * SIGMA**2
    return nominal, q, points, cov


def _dense(model: DistanceModel, monkeypatch, **kw):
    """The result of the dense all-rows path (the pair-sum hooks switched off)."""
    with monkeypatch.context() as m:
        m.setattr(DistanceModel, "has_normal_equations", property(lambda self: False))
        m.setattr(DistanceModel, "gram_factor", lambda self, x, free: None)
        return calibrate(model, **kw)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))))


def test_weak_direction_rank_and_covariance_equal_the_dense_result(monkeypatch):
    # joints within ±0.02 rad: one direction with σ/σ₁ ≈ 6e-4 (below the 1e-3 weak limit)
    robot, q, points, _ = _case(200, 0.02)
    model = DistanceModel.build(robot, q, points, pairs="all", sigma=SIGMA)
    new, ref = calibrate(model), _dense(model, monkeypatch)
    a, b = new.identifiability, ref.identifiability
    assert a.rank == b.rank == 11
    assert np.array_equal(a.identifiable, b.identifiable)
    assert [f.describe() for f in a.fixed] == [f.describe() for f in b.fixed]
    s_a, s_b = a.singular_values, b.singular_values
    live = s_b > 1e-8 * s_b[0]  # the rest are rounding in both (≤ 1e-13 of the largest)
    assert live.sum() == a.rank
    assert _rel(s_a[live], s_b[live]) < 1e-9
    assert np.all(s_a[~live] < 1e-13 * s_a[0]) and np.all(s_b[~live] < 1e-13 * s_b[0])
    assert a.condition == pytest.approx(b.condition, rel=1e-9)
    assert len(a.weak) == len(b.weak) == 1
    wa, wb = a.weak[0], b.weak[0]
    assert wa.ratio == pytest.approx(wb.ratio, rel=1e-9)
    assert list(wa.components) == list(wb.components)
    sign = np.sign(next(iter(wb.components.values())) * next(iter(wa.components.values())))
    for name, value in wb.components.items():
        assert sign * wa.components[name] == pytest.approx(value, rel=1e-9)
    # the fit: along the weak direction the cost is flat, and either solver stops where a
    # step lowers the SSR (~ m σ² = 2·10⁴ σ²) by less than ftol = 1e-14 of it, i.e.
    # anywhere within ~1.4e-5 of the parameters' σ: the two agree to that, not to 1e-9
    # (the well-determined 200-pose case agrees to 1e-10 m: test_distance_all_scale)
    cols = np.flatnonzero(b.identifiable)
    dx = np.max(np.abs(new.x - ref.x)[cols] / ref.std[cols])
    c_a, c_b = new.covariance, ref.covariance
    dc = np.max(np.abs(c_a - c_b) / np.sqrt(np.outer(np.diag(c_b), np.diag(c_b))))
    assert dx < 1.4e-5
    # the covariance at two points that far apart (4e-7 m along a direction with
    # σ/σ₁ = 6e-4): 4e-6 of σ_i σ_j measured, 1.4e-5 with single-threaded BLAS (the stopping
    # points moved, within dx above); the same point gives 1e-12 (first test file)
    assert dc < 5e-5
    assert new.after.rms == pytest.approx(ref.after.rms, rel=1e-9)
    assert new.before.rms == pytest.approx(ref.before.rms, rel=1e-9)
    # per pose: the stopping point along the weak direction moves each by < 0.1 nm
    np.testing.assert_allclose(new.after.per_pose_rms, ref.after.per_pose_rms, rtol=0, atol=1e-10)
    assert new.sigma_hat == pytest.approx(ref.sigma_hat, rel=1e-9)


def test_null_directions_of_a_free_base_are_found_as_the_dense_rows_find_them(monkeypatch):
    """A distance does not see the base: freed, base.* must come out not identifiable, with
    the same combinations as from the rows (JᵀJ alone would show those directions at
    √ε ≈ 1e-8 of the largest singular value, the rank tolerance itself)."""
    robot, q, points, _ = _case(120, 2.0, seed=7)
    model = DistanceModel.build(robot, q, points, pairs="all", sigma=SIGMA)
    free = (*DH_PATTERNS, *TOOL_PATTERNS, "base.*")
    new, ref = calibrate(model, free=free), _dense(model, monkeypatch, free=free)
    a, b = new.identifiability, ref.identifiability
    assert a.rank == b.rank
    assert np.array_equal(a.identifiable, b.identifiable)
    base = [k for k, n in enumerate(model.layout.names) if n.startswith("base.")]
    assert not a.identifiable[base].any()
    assert [f.describe() for f in a.fixed] == [f.describe() for f in b.fixed]
    # the factor's null directions are at rounding level, as the rows' are
    mask = np.zeros(len(model.layout), dtype=bool)
    mask[[k for k, n in enumerate(model.layout.names) if n.startswith(("j", "tool", "base"))]] = (
        True
    )
    factor = model.gram_factor(model.x0, mask)
    units = parameter_units(model.layout)
    s = np.linalg.svd(factor[:, mask] * units[mask], compute_uv=False)
    s_rows = np.linalg.svd(model.jacobian(model.x0)[:, mask] * units[mask], compute_uv=False)
    assert np.sum(s > 1e-8 * s[0]) == np.sum(s_rows > 1e-8 * s_rows[0])
    assert np.all(s[s < 1e-8 * s[0]] < 1e-13 * s[0])


@pytest.mark.parametrize("weighted", [False, True])
def test_blocks_and_weights_computed_per_block_equal_the_dense_products(weighted, monkeypatch):
    """Several blocks (a small block size), the weights from the point covariances per block
    (no stored pair list) and from the model's stored list: the dense rows' JᵀJ, Jᵀr, SSR
    and noise products."""
    robot, q, points, cov = _case(90, 2.0, seed=6, anisotropic=weighted)
    model = DistanceModel.build(robot, q, points, pairs="all", point_covariance=cov)
    monkeypatch.setattr(pn, "PAIRS_PER_BLOCK", 700)
    x = model.x0 + np.random.default_rng(1).normal(0, 1e-5, model.x0.size)
    cols = np.arange(0, len(model.layout), 2)
    jac, r = model.jacobian(x)[:, cols], model.residuals(x)
    noise = model.noise_map(x)
    p = tcp_positions(robot, q, x)
    jp = parameter_jacobian(robot, q, x)[:, :, cols]
    c = model._point_cov()
    for stored in (model._stored(), None):
        eq = pn.pair_normal_equations(p, jp, points, c, level="noise", stored=stored)
        nrm = jac.T @ jac
        np.testing.assert_allclose(eq.normal, nrm, rtol=1e-10, atol=1e-12 * np.abs(nrm).max())
        g = jac.T @ r
        np.testing.assert_allclose(eq.gradient, g, rtol=1e-8, atol=1e-11 * np.abs(g).max())
        assert eq.ssr == pytest.approx(float(r @ r), rel=1e-11)
        want = noise.T @ jac
        np.testing.assert_allclose(eq.noise_t_jac, want, rtol=1e-9, atol=1e-11 * np.abs(want).max())
        assert eq.noise_frob2 == pytest.approx(float(noise.multiply(noise).sum()), rel=1e-11)
        for level in ("cost", "gradient"):
            low = pn.pair_normal_equations(
                p, None if level == "cost" else jp, points, c, level=level, stored=stored
            )
            assert low.ssr == pytest.approx(eq.ssr, rel=1e-13)
            assert low.normal is None
        np.testing.assert_allclose(low.gradient, eq.gradient, rtol=1e-13, atol=1e-25)


def _peak_bytes(n: int) -> tuple[int, int]:
    robot, q, points, _ = _case(n, 2.0, seed=2)
    p = tcp_positions(robot, q)
    jp = parameter_jacobian(robot, q)[:, :, :11]
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        eq = pn.pair_normal_equations(p, jp, points, None, level="normal")
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    return eq.rows, peak


def test_the_sums_hold_no_pair_list_in_memory():
    """The sums' peak allocation is a block's (~49,000 pairs), whatever the number of
    pairs: 4× the pairs (600 → 1,200 points) does not raise it, and at 1,200 points it is
    a fifth of the dense Jacobian (11 floats per pair, 63 MB); at 10⁴ points it stays
    ~7 MB where the Jacobian would be 4.4 GB."""
    rows_small, peak_small = _peak_bytes(600)
    rows, peak = _peak_bytes(1200)
    assert rows == 1200 * 1199 // 2 and rows > 3.9 * rows_small
    assert peak < 1.3 * peak_small
    assert peak < 0.2 * 8 * 11 * rows


def test_the_fit_evaluates_the_normal_matrix_once_per_millimetre_of_travel(monkeypatch):
    """A trial point costs one pass over the distances; JᵀJ is evaluated at the start, when
    the parameters have moved > 10 mm / 10 mrad, and at the solution (covariance); the
    fit stops when the decrease left is below the cost's rounding, where the solver on
    the rows goes on with trial steps that rounding rejects; the same minimum."""
    robot, q, points, _ = _case(150, 2.0, seed=3)
    model = DistanceModel.build(robot, q, points, pairs="all", sigma=SIGMA)
    res = calibrate(model)
    cols = np.flatnonzero(res.identifiability.identifiable)
    units = parameter_units(model.layout)
    inf = np.full(model.x0.size, np.inf)
    settings = FitSettings(units, -inf, inf, 1e-4, None, 1e-14)
    sol = fit_columns(model, cols, model.x0.copy(), settings)
    assert sol.success and sol.status == 2
    assert sol.n_normal <= 3
    # the same minimum as the solver on the rows
    with monkeypatch.context() as m:
        m.setattr(DistanceModel, "has_normal_equations", property(lambda self: False))
        rows = fit_columns(model, cols, model.x0.copy(), settings)
    # within what ftol = 1e-14 of the SSR allows either solver (~1.4e-5 σ, see above)
    assert np.max(np.abs(sol.x - rows.x) / res.std[cols]) < 1.4e-5
    assert sol.nfev < rows.nfev


def test_very_weak_directions_are_not_taken_for_rigid_motions():
    """Joints within ±0.002 rad: three weak directions down to σ/σ₁ ≈ 6e-5; none of them
    is a rigid motion of the points, and the factor keeps all three as the rows do."""
    robot, q, points, _ = _case(120, 0.002)
    model = DistanceModel.build(robot, q, points, pairs="all", sigma=SIGMA)
    mask = free_mask(model, None, None)
    a = analyse_identifiability(model.gram_factor(model.x0, mask), model.layout, mask)
    b = analyse_identifiability(model.jacobian(model.x0), model.layout, mask)
    assert a.rank == b.rank == 11
    assert len(a.weak) == len(b.weak) == 3
    for wa, wb in zip(a.weak, b.weak, strict=True):
        assert wa.ratio == pytest.approx(wb.ratio, rel=1e-8)
    assert min(w.ratio for w in b.weak) < 1e-4
