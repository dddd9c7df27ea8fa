"""Parameter covariance from an identification Jacobian: one computation for the solve
and for planning's predicted uncertainties.

The Jacobian's columns are scaled by the parameters' units (1 m, 1 rad, 1) first, so that
the singular value decomposition sees comparable columns; a tall Jacobian is replaced by
its R factor (``JᵀJ = RᵀR``: the same singular values and right singular vectors, without
the m × k left factor — 110 MB for a 200,000-pose position fit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse
from numpy.typing import NDArray

from wirecal.identification._models import ResidualModel

Array = NDArray[np.float64]


def scaled_svd(js: Array) -> tuple[Array, Array]:
    """Singular values and right singular vectors (rows of Vᵀ) of ``js`` (m, k)."""
    if js.shape[0] > 4 * js.shape[1]:
        js = np.asarray(np.linalg.qr(js, mode="r"))  # an array for mode "r" (typed QRResult)
    _, s, vt = np.linalg.svd(js, full_matrices=False)
    return s, vt


def parameter_covariance(jac: Array, units: Array, variance: float) -> tuple[Array, Array]:
    """``variance · (JᵀJ)⁻¹`` of the columns of ``jac`` (m, k) [physical units], computed on
    the unit-scaled Jacobian, and that Jacobian's singular values.

    A column combination the data do not determine (a zero singular value) shows as inf/NaN
    entries, not as an error: the caller decides what to report.
    """
    s, vt = scaled_svd(jac * units)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_scaled = (vt.T / s**2) @ vt
    return variance * inv_scaled * np.outer(units, units), s


@dataclass(frozen=True)
class FitCovariance:
    """Covariance of the base set, its stds, the scaled singular values, the residuals'
    dof and SSR, the noise dof tr Q (the expected SSR/σ² of the measurement errors) and
    tr Q² (None for independent rows; see ``_chi2``)."""

    covariance: Array
    std: Array
    singular_values: Array
    dof: int
    ssr: float
    noise_dof: float
    noise_dof2: float | None = None


def trace_q2_bounds(frob_s2: float, h: Array, lmax: float) -> tuple[float, float]:
    """Bounds on tr Q² without the pass for tr(Hᵀ S H) (all pairs of many points;
    ``_trace_q2``'s terms, ``lmax`` ≥ S's largest eigenvalue): ‖T‖²_F ≤ tr(Hᵀ S H) ≤
    λ_max tr T with T = HᵀH = Uᵀ G Gᵀ U (the first as tr(Hᵀ S H) − ‖T‖²_F = ‖P G H‖²_F ≥ 0),
    so ``‖S‖² − 2 λ_max tr T + ‖T‖² ≤ tr Q² ≤ ‖S‖² − ‖T‖²``. The fit uses the upper
    bound: ν = (tr Q)²/tr Q² is then at most the exact one (a wider spread: the test leans
    to "consistent"), by ‖P G H‖²_F / tr Q², measured 2.6–2.9 in ν (0.03 relative at 40
    poses, 1.3·10⁻³ at 1,000, ~10⁻⁴ at 10⁴: SE4300, all pairs). The lower bound (block
    Gershgorin λ_max) guarantees it: 1,000 poses ν ∈ [2,276, 2,345] (exact 2,279); the
    range shrinks as 1/n (tr T ~ k n, ‖S‖² ~ n³)."""
    hth = h.T @ h
    t2 = float(np.sum(hth * hth))
    return float(frob_s2 - 2.0 * lmax * np.trace(hth) + t2), float(frob_s2 - t2)


def _trace_q2(frob_s2: float, g_h2: float, h: Array) -> float:
    """tr Q² of Q = Gᵀ P G, P = I − U Uᵀ: with S = GᵀG and H = Gᵀ U (q, k),
    ``tr Q² = ‖S‖²_F − 2 tr(Hᵀ S H) + ‖Hᵀ H‖²_F``, tr(Hᵀ S H) = ‖G H‖²_F (``g_h2``)."""
    hth = h.T @ h
    return float(frob_s2 - 2.0 * g_h2 + np.sum(hth * hth))


def fit_covariance(
    fit_model: ResidualModel,
    x: Array,
    jb: Array,
    r: Array,
    units: Array,
    noise_products: tuple | None = None,
    rows: tuple[float, int] | None = None,
) -> FitCovariance:
    """Covariance of the fitted columns ``jb`` (m, k) at ``x`` with residuals ``r``.

    Independent residuals: ``σ̂² (JᵀJ)⁻¹``, σ̂² = SSR/dof. Residuals that share measurement
    errors (the model's ``noise_map`` D, r ≈ D ε with ε iid of variance σ_ε²): the sandwich
    ``(JᵀJ)⁻¹ Jᵀ D Dᵀ J (JᵀJ)⁻¹ σ_ε²``, σ_ε² from ``E[SSR] = σ_ε² tr(P D Dᵀ)``, P the
    projector off the columns of J. ``jb`` may be any factor with the same ``JᵀJ`` when
    ``noise_products`` gives ``Dᵀ J`` (q, k) and ``|D|²_F`` (a fit on normal equations),
    optionally followed by ``|DᵀD|²_F`` and a function ``H ↦ |D H|²_F`` of a (q, c) array
    for tr Q² (without them the χ² test treats the rows as independent).
    """
    # rows: (SSR, number of rows) when the residual list is not formed (all pairs)
    dof = (r.size if rows is None else rows[1]) - jb.shape[1]
    ssr = float(r @ r) if rows is None else float(rows[0])
    sigma_hat2 = ssr / dof if dof > 0 else np.nan
    cov, s = parameter_covariance(jb, units, sigma_hat2)
    noise_dof = float(dof)
    noise_dof2 = None
    noise = fit_model.noise_map(x) if noise_products is None else None
    if (noise is not None or noise_products is not None) and dof > 0:
        js = jb * units
        _, vt = scaled_svd(js)
        if noise is not None:
            dt_js, frob2 = noise.T @ js, float(noise.multiply(noise).sum())
        else:
            assert noise_products is not None
            dt_js, frob2 = noise_products[0] * units, noise_products[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            dt_u = (vt @ dt_js.T) / s[:, None]  # Uᵀ D with U = J V S⁻¹, (k, q)
            a_scaled = (vt.T / s) @ dt_u  # (JᵀJ)⁻¹ Jᵀ D in scaled parameters
        noise_dof = float(frob2 - np.sum(dt_u**2))
        cov = (ssr / noise_dof) * (a_scaled @ a_scaled.T) * np.outer(units, units)
        if noise is not None:
            gram = noise.T @ noise if noise.shape[1] <= noise.shape[0] else noise @ noise.T
            gram = scipy.sparse.csr_array(gram)
            noise_dof2 = _trace_q2(
                float(gram.multiply(gram).sum()), float(np.sum((noise @ dt_u.T) ** 2)), dt_u.T
            )
        elif noise_products is not None and len(noise_products) >= 4:
            frob_s2, gh2 = float(noise_products[2]), noise_products[3]
            if gh2 is not None:
                noise_dof2 = _trace_q2(frob_s2, float(gh2(dt_u.T)), dt_u.T)
            else:
                noise_dof2 = trace_q2_bounds(frob_s2, dt_u.T, float(noise_products[4]))[1]
    std = np.sqrt(np.clip(np.diag(cov), 0, None)) if cov.size else np.zeros(0)
    return FitCovariance(cov, std, s, dof, ssr, noise_dof, noise_dof2)


def strong_correlations(
    names: tuple[str, ...] | list[str], cov: Array, std: Array, cols: NDArray[np.intp]
) -> tuple[tuple[str, str, float], ...]:
    """Pairs of fitted parameters whose correlation exceeds 0.9 in magnitude."""
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    return tuple(
        (names[cols[i]], names[cols[j]], float(corr[i, j]))
        for i in range(cols.size)
        for j in range(i + 1, cols.size)
        if abs(corr[i, j]) > 0.9
    )
