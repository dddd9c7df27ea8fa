"""The χ² test of a fit's residuals against the stated noise, with the sentence that
interprets it.

Derivation (residuals that share errors). Near the solution the residuals are
``r ≈ P G ε``: ε the underlying measurement errors (iid, variance σ²; for distances the
points' coordinate errors), G the model's noise map (m × q, how ε reaches the rows; the
identity for independent rows) and P = I − J N⁻¹ Jᵀ the projector off the fit's columns.
Then ``SSR/σ² = εᵀ Q ε / σ²`` with ``Q = Gᵀ P G`` (q × q, symmetric, positive
semi-definite), i.e. ``Σ_k λ_k χ²₁`` over Q's eigenvalues λ_k: mean ``tr Q``, variance
``2 tr Q²``. It is a χ² on ``tr Q`` dof only when every λ_k is 0 or 1 (P G Gᵀ a
projector: independent rows, G = I, ν = m − rank). With shared errors the λ_k spread (all
pairs of n points: ~3n/4 eigenvalues of size ~n/3 carry it) and the χ² on tr Q dof has
far too little spread: at 10⁴ poses a ratio of 1.008 is 0.5σ of the true spread but 40σ
of the χ²'s on m = 5·10⁷ dof.

The test therefore matches the first two moments (Satterthwaite 1946, Box 1954):
``SSR/σ² ≈ c · χ²_ν`` with ``c = tr Q² / tr Q`` and ``ν = (tr Q)² / tr Q²`` (the same
mean and variance). ν is the effective dof (≤ tr Q, = tr Q exactly for independent rows),
the p-value is that of ``SSR/(σ² c)`` on ν dof, and the ratio ``SSR/(σ² tr Q)`` keeps its
meaning (expectation 1; its spread is √(2/ν), not √(2/tr Q)). The tail of a weighted sum
of χ²₁ is matched well by this when no single λ_k dominates (ν ≫ 1; the fits here have
ν of tens to thousands).
"""

from __future__ import annotations

import numpy as np


def chi2_test(ssr: float, sigma: float, dof: float, trace_q2: float | None = None) -> dict:
    """χ² of ``SSR/σ²`` against the stated noise, with a sentence that interprets it.

    ``dof`` is E[SSR/σ²] = tr Q (for independent rows the residual dof m − rank);
    ``trace_q2`` tr Q² when the residuals share errors (None: independent, tr Q² = tr Q).
    The p-value is that of ``c · χ²_ν`` (module docstring). Returns ``{"statistic",
    "dof", "expected", "effective", "p_value", "ratio", "interpretation"}``: ``dof`` ν
    (the effective dof), ``expected`` tr Q, ``effective`` whether ν differs from tr Q
    (shared errors), ``ratio`` SSR/(σ² tr Q), whose square root is the residuals' size in
    units of the stated noise.
    """
    import scipy.stats  # ~0.5 s to import: only when a stated noise asks for the test

    stat = ssr / sigma**2
    expected = float(dof)
    ratio = stat / expected
    nu, scale = expected, 1.0
    shared = trace_q2 is not None and np.isfinite(trace_q2) and trace_q2 > 0
    if shared:
        assert trace_q2 is not None
        scale = float(trace_q2) / expected
        nu = expected / scale
    p_high = float(scipy.stats.chi2.sf(stat / scale, nu))
    p_low = float(scipy.stats.chi2.cdf(stat / scale, nu))
    times = float(np.sqrt(ratio))
    if p_high < 1e-3:
        text = (
            f"residuals {times:.2g}× the stated noise: unmodelled errors remain, or the noise "
            "is understated"
        )
    elif p_low < 1e-3:
        text = (
            f"residuals {times:.2g}× the stated noise: smaller than stated; the stated noise "
            "is too large (or the data were smoothed)"
        )
    else:
        text = (
            f"residuals {times:.2g}× the stated noise: consistent with it (the model "
            "explains the data down to the noise)"
        )
    return {
        "statistic": float(stat),
        "dof": float(nu) if shared else dof,
        "expected": expected,
        "effective": bool(shared),
        "p_value": p_high,
        "ratio": float(ratio),
        "interpretation": text,
    }


def fit_chi2(
    sigma: float | None, ssr: float, dof: int, noise_dof: float, noise_dof2: float | None = None
) -> dict | None:
    """:func:`chi2_test` of a fit, ``None`` without a stated noise or without dof.

    With shared errors the stated sigma is that of the underlying measurements (the point
    coordinates), ``noise_dof`` = tr Q = tr(P G Gᵀ), the expected SSR/σ², and
    ``noise_dof2`` = tr Q² (None: independent rows).
    """
    if not sigma or dof <= 0:
        return None
    return chi2_test(ssr, sigma, noise_dof, noise_dof2)


def chi2_line(c: dict) -> str:
    """The χ² test in one phrase for the CLI and the API's summary: ``χ² = S on ν dof``,
    or with shared errors ``χ²/E 1.008 (ν = 7,512 effective dof)``."""
    if c.get("effective"):
        return (
            f"χ² = {c['statistic']:.1f}, expected {c['expected']:.6g} (ratio "
            f"{c['ratio']:.3f}, ν = {c['dof']:,.0f} effective dof, p = {c['p_value']:.3g})"
        )
    return (
        f"χ² = {c['statistic']:.1f} on {c['dof']:.6g} dof (ratio {c['ratio']:.3f}, "
        f"p = {c['p_value']:.3g})"
    )
