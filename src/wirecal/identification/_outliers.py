"""Outlier poses of a robust fit, and the identifiability of what remains without them.

The all-pairs distance model flags its poses by the same rule on its implicit rows
(``_pairs_stats.flag_outlier_poses_pairs``); its robust fit itself runs on the rows, so it
is refused above ``DENSE_PAIRS`` pairs (:func:`check_robust_size`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._blocks import gram_equivalent
from wirecal.identification._identifiability import (
    Identifiability,
    analyse_identifiability,
    structural_point,
)
from wirecal.identification._models import ResidualModel
from wirecal.identification._pairs_stats import DENSE_PAIRS, flag_outlier_poses_pairs

Array = NDArray[np.float64]


def flag_outlier_poses(model: ResidualModel, x: ArrayLike, k: float) -> NDArray[np.intp]:
    """Poses whose residuals exceed ``k`` robust σ, found one at a time (0-based, sorted).

    σ is 1.4826 × the median absolute deviation of the model's raw (unwhitened) residuals.
    The worst pose — by the RMS of every residual row that involves it (a distance involves
    two poses) — is flagged and its rows set aside, then the next, until none exceeds k σ:
    a bad point raises the pairs of its partners too, and must not take them along.
    """
    if getattr(model, "has_normal_equations", False):  # all pairs: the rows stay implicit
        pts = model.model_points(x)  # type: ignore[attr-defined]
        return flag_outlier_poses_pairs(pts, model.points, k)  # type: ignore[attr-defined]
    r = np.asarray(model.raw_residuals(x), dtype=float)
    involved = model.row_poses()
    sig = max(1.4826 * float(np.median(np.abs(r - np.median(r)))), 1e-15)
    alive = np.ones(r.size, dtype=bool)
    flagged: list[int] = []
    while alive.any() and len(flagged) < model.n_poses:
        sq = np.zeros(model.n_poses)
        cnt = np.zeros(model.n_poses)
        for col in involved.T:
            sq += np.bincount(col[alive], weights=r[alive] ** 2, minlength=model.n_poses)
            cnt += np.bincount(col[alive], minlength=model.n_poses)
        stat = np.sqrt(np.divide(sq, cnt, out=np.zeros_like(sq), where=cnt > 0))
        worst = int(np.argmax(stat))
        if stat[worst] <= k * sig:
            break
        flagged.append(worst)
        alive &= ~np.any(involved == worst, axis=1)
    return np.array(sorted(flagged), dtype=np.intp)


def check_robust_size(model: ResidualModel, loss: str) -> None:
    """Refuse a robust loss on an all-pairs distance model of more than ``DENSE_PAIRS``
    pairs: the robust fit runs on the pair rows themselves (their Jacobian alone would be
    m × k × 8 bytes)."""
    if not getattr(model, "has_normal_equations", False) or model.n_residuals <= DENSE_PAIRS:
        return
    n_max = int((1 + np.sqrt(1 + 8 * DENSE_PAIRS)) // 2)
    raise DataError(
        f"{model.name} model: a robust loss ({loss}) fits the pair rows themselves, at most "
        f"{DENSE_PAIRS:,} pairs ({n_max:,} poses); these {model.n_poses:,} poses have "
        f"{model.n_residuals:,}: use the linear loss, or the distance model of consecutive pairs"
    )


def reanalysed(
    fit_model: ResidualModel, x0: Array, mask: NDArray[np.bool_], rtol: float, old: Identifiability
) -> Identifiability:
    """The identifiability of what remains after the outlier poses were removed; what only
    the flagged poses excited is now fixed, with that reason."""
    xs = structural_point(fit_model.layout, x0)
    gram = getattr(fit_model, "gram_factor", None)  # all pairs: from blocks of rows
    jac = gram(xs, mask) if gram is not None else None
    if jac is None:
        jac = gram_equivalent(fit_model.structural_jacobian(xs), mask)
    new = analyse_identifiability(jac, fit_model.layout, mask, rtol=rtol)
    lost = set(fit_model.layout.names_where(old.identifiable & ~new.identifiable))
    if not lost:
        return new
    why = "only the poses flagged as outliers determined it"
    fixed = tuple(replace(f, reason=why) if f.name in lost else f for f in new.fixed)
    return replace(new, fixed=fixed)
