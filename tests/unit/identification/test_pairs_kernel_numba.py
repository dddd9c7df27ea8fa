"""The all-pairs sums' kernels (issue 17.3): the compiled (numba) tiles and the numpy rows
give the same sums to 1e-12; tiles of any size (partial ones included) give the dense
rows' products; a free set with dependent columns gives the same sums through its column
basis; with the compiled kernel off the numpy one runs and a note says so."""

from __future__ import annotations

import numpy as np
import pytest

import wirecal.identification._pairs_kernel as pk
import wirecal.identification._pairs_normal as pn
from wirecal.identification import DistanceModel
from wirecal.io import load_robot
from wirecal.kinematics import parameter_jacobian, tcp_positions

SIGMA = 0.05e-3  # [m]


def _points(n: int, seed: int, weighted: bool):
    """SE4300 points of a perturbed truth (random joints), with anisotropic covariances."""
    rng = np.random.default_rng(seed)
    robot = load_robot("se4300")
    lim = robot.limits
    q = rng.uniform(np.maximum(lim[:, 0], -2.0), np.minimum(lim[:, 1], 2.0), (n, robot.n_axes))
    x = robot.parameter_vector()
    truth = robot.with_parameter_vector(x + rng.normal(0, 1e-4, x.size) * (x != 0))
    points = tcp_positions(truth, q) + rng.normal(0, SIGMA, (n, 3))
    cov = None
    if weighted:
        a = rng.normal(0, 1, (n, 3, 3)) * SIGMA
        cov = a @ np.swapaxes(a, 1, 2) + np.eye(3) * SIGMA**2
    return robot, q, points, cov


def _rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def _sums(model: DistanceModel, stored: bool, level: str):
    x = model.x0 + np.random.default_rng(1).normal(0, 1e-5, model.x0.size)
    cols = np.arange(0, len(model.layout), 2)
    p = tcp_positions(model.robot, model.q, x)
    jp = None if level == "cost" else parameter_jacobian(model.robot, model.q, x)[:, :, cols]
    return pn.pair_normal_equations(
        p,
        jp,
        model.points,
        model._point_cov(),
        level=level,
        stored=model._stored() if stored else None,
    )


@pytest.mark.parametrize("weighted", [False, True])
@pytest.mark.parametrize("stored", [False, True])
def test_compiled_and_numpy_kernels_give_the_same_sums(weighted, stored, monkeypatch):
    """Every level, weighted or not, distances from the points or from the stored list,
    tiles of 32 (the last one partial): numba's sums equal numpy's to 1e-12 relative."""
    pytest.importorskip("numba")
    _, on = pk.kernel()
    if not on:
        pytest.skip("the compiled kernel is turned off (WIRECAL_NUMBA=0)")
    robot, q, points, cov = _points(77, 5, weighted)
    model = DistanceModel.build(robot, q, points, pairs="all", point_covariance=cov)
    monkeypatch.setattr(pn, "TILE", 32)
    for level in ("cost", "gradient", "normal", "noise"):
        monkeypatch.setattr(pn, "COMPILED_FROM", 0)
        a = _sums(model, stored, level)
        monkeypatch.setattr(pn, "COMPILED_FROM", 10**18)
        b = _sums(model, stored, level)
        assert a.ssr == pytest.approx(b.ssr, rel=1e-12, abs=0)
        assert a.ssr_floor == pytest.approx(b.ssr_floor, rel=1e-12, abs=0)
        if level != "cost":
            assert _rel(a.gradient, b.gradient) < 1e-12
        if level in ("normal", "noise"):
            assert _rel(a.normal, b.normal) < 1e-12
        if level == "noise":
            assert _rel(a.noise_t_jac, b.noise_t_jac) < 1e-12
            assert a.noise_frob2 == pytest.approx(b.noise_frob2, rel=1e-12, abs=0)


@pytest.mark.parametrize("tile", [7, 16, 64])
def test_tiles_of_any_size_give_the_dense_rows_products(tile, monkeypatch):
    """Weighted points, tiles that do not divide n (a partial last tile, diagonal tiles):
    JᵀJ, Jᵀr, SSR and the noise map's products of the dense rows (compiled kernel)."""
    pytest.importorskip("numba")
    if not pk.kernel()[1]:
        pytest.skip("the compiled kernel is turned off (WIRECAL_NUMBA=0)")
    robot, q, points, cov = _points(45, 8, True)
    model = DistanceModel.build(robot, q, points, pairs="all", point_covariance=cov)
    monkeypatch.setattr(pn, "TILE", tile)
    monkeypatch.setattr(pn, "COMPILED_FROM", 0)
    x = model.x0 + np.random.default_rng(1).normal(0, 1e-5, model.x0.size)
    cols = np.arange(0, len(model.layout), 2)
    jac, r, noise = model.jacobian(x)[:, cols], model.residuals(x), model.noise_map(x)
    eq = _sums(model, False, "noise")
    nrm = jac.T @ jac
    np.testing.assert_allclose(eq.normal, nrm, rtol=1e-10, atol=1e-12 * np.abs(nrm).max())
    g = jac.T @ r
    np.testing.assert_allclose(eq.gradient, g, rtol=1e-8, atol=1e-11 * np.abs(g).max())
    assert eq.ssr == pytest.approx(float(r @ r), rel=1e-11)
    want = noise.T @ jac
    np.testing.assert_allclose(eq.noise_t_jac, want, rtol=1e-9, atol=1e-11 * np.abs(want).max())
    assert eq.noise_frob2 == pytest.approx(float(noise.multiply(noise).sum()), rel=1e-11)


def test_dependent_columns_give_the_same_sums_through_the_column_basis(monkeypatch):
    """A free set whose point Jacobian has dependent columns (2 of 6 are combinations of
    the others, and j1.a is a rigid motion of the points) is summed through a basis of its
    rank: the same JᵀJ and noise products as with all 6 (the basis switched off) to 1e-12
    of their size."""
    robot, q, points, _ = _points(60, 9, False)
    p = tcp_positions(robot, q)
    jp = parameter_jacobian(robot, q)[:, :, [0, 5, 10, 15]]
    jp = np.concatenate([jp, jp[:, :, :1] + 2 * jp[:, :, 1:2], jp[:, :, 2:3] - jp[:, :, 3:4]], 2)
    jt = np.ascontiguousarray(pn._off_rigid(p, jp).transpose(1, 0, 2))
    basis, w_t = pn._column_basis(jt)
    rank = int(np.linalg.matrix_rank(jt.reshape(-1, 6)))
    assert basis.shape[2] == rank < 6 and w_t is not None
    np.testing.assert_allclose(basis.reshape(-1, rank) @ w_t, jt.reshape(-1, 6), atol=1e-13)
    a = pn.pair_normal_equations(p, jp, points, None, level="noise")
    monkeypatch.setattr(pn, "RANK_TOL", 0.0)  # every column kept
    b = pn.pair_normal_equations(p, jp, points, None, level="noise")
    assert _rel(a.normal, b.normal) < 1e-12
    assert _rel(a.noise_t_jac, b.noise_t_jac) < 1e-12
    assert _rel(a.gradient, b.gradient) < 1e-12


def test_with_the_compiled_kernel_off_numpy_runs_and_a_note_says_so(monkeypatch):
    """WIRECAL_NUMBA=0 (or numba absent): the numpy kernel, and a one-line note."""
    monkeypatch.setenv("WIRECAL_NUMBA", "0")
    monkeypatch.setattr(pk, "_COMPILED", [])
    fn, on = pk.kernel()
    assert fn is None and not on
    note = pk.fast_path_note()
    assert note is not None and "numpy" in note and "\n" not in note
    assert pn.pair_kernel(10**9) is None


def test_a_distance_all_calibration_without_the_kernel_says_so(monkeypatch):
    """From COMPILED_FROM pairs on, a distance-all run without the compiled kernel carries
    the note (here the threshold lowered to 30 poses); other models and smaller runs not."""
    from wirecal.pipeline import CalibrationOptions, run_calibration
    from wirecal.planning import candidate_poses
    from wirecal.simulation import paper_true_se4300, simulate_tracker_data

    monkeypatch.setenv("WIRECAL_NUMBA", "0")
    monkeypatch.setattr(pk, "_COMPILED", [])
    monkeypatch.setattr(pn, "COMPILED_FROM", 30 * 29 // 2)
    assert pn.pair_sums_note("distance-all", 29) is None
    assert pn.pair_sums_note("distance", 30) is None
    nominal = load_robot("se4300")
    rng = np.random.default_rng(3)
    q = candidate_poses(nominal, None, 30, rng).q
    data = simulate_tracker_data(paper_true_se4300(nominal), q, sigma=SIGMA, rng=rng)
    run = run_calibration(nominal, data, None, CalibrationOptions(model="distance-all"))
    assert pk.fast_path_note() in run.notes
