"""Best-fit rigid (or similarity) transform between two point sets: Kabsch / Umeyama.

Given the same physical points measured in frame A (``points_in_a``) and in frame B
(``points_in_b``), find ``A2B`` minimising ``Σ w_i |B_i − (s R A_i + t)|²`` with R a proper
rotation (det R = +1; reflections are excluded by the sign correction of Umeyama 1991,
eq. (39)–(43)) and s = 1 unless ``with_scale=True``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry._checks import check_array, check_points
from wirecal.geometry._fit import DEGENERACY_TOL

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RigidFit:
    """Result of :func:`fit_rigid_transform`.

    Attributes
    ----------
    A2B : ndarray, shape (4, 4)
        Maps coordinates in frame A to frame B; with a scale the upper-left block is s R.
    rotation : ndarray, shape (3, 3) — R, det R = +1
    translation : ndarray, shape (3,) — t [m, in frame B]
    scale : float — s (1.0 unless fitted)
    residuals : ndarray, shape (n_points,) — ``|B_i − A2B(A_i)|`` [m]
    rms : float — unweighted RMS of ``residuals`` [m]
    """

    A2B: Array
    rotation: Array
    translation: Array
    scale: float
    residuals: Array
    rms: float


def fit_rigid_transform(
    points_in_a: ArrayLike,
    points_in_b: ArrayLike,
    *,
    weights: ArrayLike | None = None,
    with_scale: bool = False,
) -> RigidFit:
    """Least-squares transform ``A2B`` taking ``points_in_a`` onto ``points_in_b``.

    Parameters
    ----------
    points_in_a : array_like, shape (n_points, 3) — points in frame A [m]
    points_in_b : array_like, shape (n_points, 3) — the same points in frame B [m]
    weights : array_like, shape (n_points,), optional
        Non-negative weights (e.g. 1/σ_i²); default all equal.
    with_scale : bool
        Also fit a uniform scale s (Umeyama); off by default (rigid, Kabsch).

    Returns
    -------
    RigidFit

    Raises
    ------
    DataError
        Shapes differ or are not (n, 3), fewer than 3 points, non-finite values, bad weights,
        or points (with non-zero weight) that are coincident or collinear, for which the
        rotation is not determined.
    """
    a = check_points(points_in_a, "points_in_a", 3)
    b = check_points(points_in_b, "points_in_b", 3)
    if a.shape != b.shape:
        raise DataError(
            f"points_in_a and points_in_b must have the same shape, got {a.shape} and {b.shape}"
        )
    n = a.shape[0]
    if weights is None:
        w = np.full(n, 1.0 / n)
    else:
        w = check_array(weights, "weights", (n,))
        if np.any(w < 0):
            row = int(np.flatnonzero(w < 0)[0])
            raise DataError(f"weights: entry {row} must be >= 0, got {w[row]}")
        if w.sum() <= 0:
            raise DataError("weights: at least one weight must be positive")
        w = w / w.sum()
    mean_a, mean_b = w @ a, w @ b
    ca, cb = a - mean_a, b - mean_b
    sa = np.linalg.svd(np.sqrt(w)[:, None] * ca, compute_uv=False)
    if sa[0] <= 0.0 or sa[1] <= DEGENERACY_TOL * sa[0]:
        raise DataError(
            f"points_in_a: the {int(np.count_nonzero(w))} weighted points are coincident or "
            "collinear; the rotation about their line is not determined"
        )
    cov = (w[:, None] * cb).T @ ca  # Σ w_i b_i a_iᵀ, (3, 3)
    u, d, vt = np.linalg.svd(cov)
    sign = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        sign[2] = -1.0  # nearest proper rotation, not a reflection
    rotation = (u * sign) @ vt
    if with_scale:
        var_a = float(w @ np.einsum("ij,ij->i", ca, ca))
        scale = float((d * sign).sum() / var_a)
    else:
        scale = 1.0
    translation = mean_b - scale * rotation @ mean_a
    a2b = np.eye(4)  # with a scale the block is s R, not a rotation
    a2b[:3, :3] = scale * rotation
    a2b[:3, 3] = translation
    res = np.linalg.norm(b - (scale * a @ rotation.T + translation), axis=1)
    return RigidFit(a2b, rotation, translation, scale, res, float(np.sqrt(np.mean(res**2))))


__all__ = ["RigidFit", "fit_rigid_transform"]
