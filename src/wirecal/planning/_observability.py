"""Observability indices of an identification Jacobian (DESIGN.md section 4).

On the singular values σ_1 ≥ … ≥ σ_L of the scaled Jacobian (m rows, L identifiable
parameters; 1 mm ↔ 1 mrad)::

    O1 = (σ_1 ⋯ σ_L)^(1/L) / √m     (Borm & Menq; D-optimal-like, the volume of the
                                     information ellipsoid, per row)
    O2 = σ_L / σ_1                  (inverse condition number)
    O3 = σ_L                        (minimum singular value: the worst direction)
    O4 = σ_L² / σ_1                 (noise amplification index, Nahvi & Hollerbach)
    O5 = 1 / Σ_i 1/σ_i              (Sun & Hollerbach)

All are "larger is better". They are evaluated from the eigenvalues of the information
matrix ``M = JᵀJ`` (σ_i² = λ_i), which lets pose selection update M by pose blocks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import as_float_array, check_array, check_finite

Array = NDArray[np.float64]

INDEX_NAMES = ("O1", "O2", "O3", "O4", "O5")


def indices_from_eigenvalues(eigenvalues: ArrayLike, n_rows: ArrayLike) -> Array:
    """O1 … O5 from eigenvalues of information matrices, batched.

    Parameters
    ----------
    eigenvalues : array_like, shape (..., L) — of ``JᵀJ`` (any order); negative rounding
        values count as 0
    n_rows : array_like, shape (...) — m, the rows of each J

    Returns
    -------
    ndarray, shape (..., 5) — O1 … O5 (0 where J is rank-deficient)
    """
    ev = check_array(eigenvalues, "eigenvalues")
    if ev.ndim < 1 or ev.shape[-1] < 1:
        raise DataError(f"eigenvalues: expected shape (..., L) with L >= 1, got {ev.shape}")
    m = check_finite(as_float_array(n_rows, "n_rows", "whole numbers >= 1"), "n_rows")
    if m.shape not in ((), ev.shape[:-1]) or np.any(m < 1) or np.any(m != np.floor(m)):
        raise DataError(
            f"n_rows: expected whole numbers >= 1 of shape () or {ev.shape[:-1]}, "
            f"got {m.tolist() if m.size <= 4 else m.shape}"
        )
    lam = np.sort(np.maximum(ev, 0.0), axis=-1)[..., ::-1]
    sv = np.sqrt(lam)
    s1, sl = sv[..., 0], sv[..., -1]
    with np.errstate(divide="ignore", invalid="ignore"):
        o1 = np.where(sl > 0, np.exp(np.mean(np.log(np.where(sv > 0, sv, 1.0)), axis=-1)), 0.0)
        o1 = o1 / np.sqrt(m)
        o2 = np.where(s1 > 0, sl / s1, 0.0)
        o4 = np.where(s1 > 0, sl**2 / s1, 0.0)
        o5 = np.where(sl > 0, 1.0 / np.sum(1.0 / np.where(sv > 0, sv, np.inf), axis=-1), 0.0)
    return np.stack([o1, o2, sl, o4, o5], axis=-1)


@dataclass(frozen=True)
class ObservabilityIndices:
    """O1 … O5 of one Jacobian and its singular values (module docstring)."""

    O1: float
    O2: float
    O3: float
    O4: float
    O5: float
    singular_values: Array
    n_rows: int

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in INDEX_NAMES}

    def __getitem__(self, name: str) -> float:
        if name not in INDEX_NAMES:
            raise DataError(f"index must be one of {', '.join(INDEX_NAMES)}, got {name!r}")
        return float(getattr(self, name))


def observability_indices(jacobian: ArrayLike) -> ObservabilityIndices:
    """O1 … O5 of a (scaled) Jacobian, shape (m, L), m ≥ 1.

    The caller scales the columns (:func:`wirecal.identification.parameter_units`) and keeps
    only identifiable parameters; a rank-deficient J gives O1 = O2 = O3 = O4 = O5 = 0.
    """
    j = check_array(jacobian, "jacobian", ("m", "L"))
    if j.shape[0] < 1 or j.shape[1] < 1:
        raise DataError(f"jacobian: expected shape (m, L) with m, L >= 1, got {j.shape}")
    sv = np.linalg.svd(j, compute_uv=False)
    full = np.zeros(j.shape[1])
    full[: sv.size] = sv
    o = indices_from_eigenvalues(full**2, j.shape[0])
    o1, o2, o3, o4, o5 = (float(v) for v in o)
    return ObservabilityIndices(o1, o2, o3, o4, o5, singular_values=full, n_rows=j.shape[0])
