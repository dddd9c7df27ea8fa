"""The χ² test of a fit's residuals against the stated noise, with the sentence that
interprets it."""

from __future__ import annotations

import numpy as np


def chi2_test(ssr: float, sigma: float, dof: float) -> dict:
    """χ² of ``SSR/σ²`` on ``dof`` degrees of freedom, with a sentence that interprets it.

    Returns ``{"statistic", "dof", "p_value", "ratio", "interpretation"}``; ``ratio`` is
    χ²/dof, whose square root is the residuals' size in units of the stated noise.
    """
    import scipy.stats  # ~0.5 s to import: only when a stated noise asks for the test

    stat = ssr / sigma**2
    ratio = stat / dof
    p_high = float(scipy.stats.chi2.sf(stat, dof))
    p_low = float(scipy.stats.chi2.cdf(stat, dof))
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
        "dof": dof,
        "p_value": p_high,
        "ratio": float(ratio),
        "interpretation": text,
    }


def fit_chi2(sigma: float | None, ssr: float, dof: int, noise_dof: float) -> dict | None:
    """:func:`chi2_test` of a fit, ``None`` without a stated noise or without dof.

    With shared errors the stated sigma is that of the underlying measurements (the point
    coordinates) and the expected SSR/σ² is tr(P D Dᵀ), the effective (noise) dof.
    """
    if not sigma or dof <= 0:
        return None
    return chi2_test(ssr, sigma, noise_dof)
