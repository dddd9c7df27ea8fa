"""Rotations and homogeneous transforms on batches of arrays.

Conventions (DESIGN.md section 3 and 5): a transform ``A2B`` maps coordinates from frame A to
frame B; a 6-vector pose ``[x, y, z, rx, ry, rz]`` means ``Trans(x, y, z) Rz(rz) Ry(ry) Rx(rx)``
(SI units: metres and radians). Functions accept scalars or arrays of angles and return
arrays with the batch shape first.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry._checks import (
    as_float_array,
    check_array,
    check_finite,
    check_rotation,
    check_transform,
)

Array = NDArray[np.float64]


def _axis_rotation(a: Array, i: int) -> Array:
    """Rotations by the angles ``a`` about coordinate axis ``i`` (0 = x, 1 = y, 2 = z)."""
    j, k = (i + 1) % 3, (i + 2) % 3
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., i, i] = 1.0
    out[..., j, j] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    out[..., k, k] = c
    return out


def rot_x(angle: ArrayLike) -> Array:
    """Rotation matrices about x, shape ``angle.shape + (3, 3)``; angle in radians."""
    return _axis_rotation(check_array(angle, "angle", unit="rad"), 0)


def rot_y(angle: ArrayLike) -> Array:
    """Rotation matrices about y, shape ``angle.shape + (3, 3)``; angle in radians."""
    return _axis_rotation(check_array(angle, "angle", unit="rad"), 1)


def rot_z(angle: ArrayLike) -> Array:
    """Rotation matrices about z, shape ``angle.shape + (3, 3)``; angle in radians."""
    return _axis_rotation(check_array(angle, "angle", unit="rad"), 2)


def matrix_from_euler_zyx(rx: ArrayLike, ry: ArrayLike, rz: ArrayLike) -> Array:
    """``Rz(rz) Ry(ry) Rx(rx)``, the rotation part of every 6-vector pose in wirecal files."""
    angles = [check_array(v, n, unit="rad") for v, n in ((rx, "rx"), (ry, "ry"), (rz, "rz"))]
    try:
        np.broadcast_shapes(*(a.shape for a in angles))
    except ValueError:
        raise DataError(
            f"rx, ry, rz: shapes {[a.shape for a in angles]} do not broadcast together"
        ) from None
    return (
        _axis_rotation(angles[2], 2) @ _axis_rotation(angles[1], 1) @ _axis_rotation(angles[0], 0)
    )


def transform_from_rotation_translation(rotation: ArrayLike, translation: ArrayLike) -> Array:
    """Stack rotations ``(..., 3, 3)`` and translations ``(..., 3)`` [m] into ``(..., 4, 4)``.

    The rotations must be proper rotation matrices (a scaled or sheared block is refused).
    """
    r = check_rotation(rotation, "rotation", batch=True)
    t = check_finite(
        as_float_array(translation, "translation", "shape (..., 3) [m]"), "translation"
    )
    if t.ndim < 1 or t.shape[-1] != 3:
        raise DataError(f"translation: expected shape (..., 3) [m], got shape {t.shape}")
    try:
        shape = np.broadcast_shapes(r.shape[:-2], t.shape[:-1])
    except ValueError:
        raise DataError(
            f"rotation {r.shape} and translation {t.shape}: batch shapes do not broadcast"
        ) from None
    out = np.zeros((*shape, 4, 4))
    out[..., :3, :3] = r
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def transform_from_pose(pose: ArrayLike) -> Array:
    """Transform(s) from 6-vector pose(s) ``[x, y, z, rx, ry, rz]`` [m, rad].

    Parameters
    ----------
    pose : array_like, shape (6,) or (n, 6)

    Returns
    -------
    ndarray, shape (4, 4) or (n, 4, 4)
        ``Trans(x, y, z) Rz(rz) Ry(ry) Rx(rx)``.
    """
    expected = "6 values [x, y, z, rx, ry, rz] [m, rad], shape (6,) or (n, 6)"
    p = as_float_array(pose, "pose", expected)
    if p.shape[-1:] != (6,):
        raise DataError(f"pose: expected {expected}, got shape {p.shape}")
    check_finite(p, "pose", "m, rad")
    rotation = _axis_rotation(p[..., 5], 2) @ _axis_rotation(p[..., 4], 1)
    rotation = rotation @ _axis_rotation(p[..., 3], 0)
    out = np.zeros((*p.shape[:-1], 4, 4))
    out[..., :3, :3] = rotation
    out[..., :3, 3] = p[..., :3]
    out[..., 3, 3] = 1.0
    return out


def pose_from_transform(transform: ArrayLike) -> Array:
    """Inverse of :func:`transform_from_pose`: ``(..., 4, 4)`` -> ``(..., 6)`` [m, rad].

    At the gimbal lock (ry = ±90°) rx is set to 0 and rz absorbs the rotation. The
    transforms must be rigid (:func:`~wirecal.geometry.check_transform`).
    """
    t = check_transform(transform, "transform", batch=True)
    r = t[..., :3, :3]
    ry = np.arctan2(-r[..., 2, 0], np.hypot(r[..., 0, 0], r[..., 1, 0]))
    rz = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    rx = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    lock = np.hypot(r[..., 0, 0], r[..., 1, 0]) < 1e-12
    rx = np.where(lock, 0.0, rx)
    rz = np.where(lock, np.arctan2(-r[..., 0, 1], r[..., 1, 1]), rz)
    return np.concatenate([t[..., :3, 3], np.stack([rx, ry, rz], axis=-1)], axis=-1)


def invert_transform(A2B: ArrayLike, name: str = "A2B") -> Array:
    """``B2A`` from a rigid ``A2B``, shape (4, 4) or (..., 4, 4): ``[Rᵀ, −Rᵀ t; 0, 1]``.

    The transforms are checked to be rigid (:func:`~wirecal.geometry.check_transform`), which
    is what makes the closed form the inverse.
    """
    t = check_transform(A2B, name, batch=True)
    rot_t = np.swapaxes(t[..., :3, :3], -1, -2)
    out = np.zeros_like(t)
    out[..., :3, :3] = rot_t
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rot_t, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def transform_points(
    A2B: ArrayLike,
    points_in_A: ArrayLike,
    *,
    name: str = "A2B",
    points_name: str = "points",
    allow_nan: bool = False,
) -> Array:
    """Points given in frame A, in frame B: ``R p + t`` for ``A2B = [R, t; 0, 1]``.

    Parameters
    ----------
    A2B : array_like, shape (4, 4) or (n, 4, 4)
        Rigid transform(s) from A to B [m]; a stack pairs each transform with one point.
    points_in_A : array_like, shape (3,) or (n, 3)
        Points in A [m] (any unit of length: the result is in the same unit as long as the
        translation of ``A2B`` is in it too).
    allow_nan : bool
        Let NaN rows through (points marked as missing stay NaN); ±inf is refused always.

    Returns
    -------
    ndarray, same shape as the points (with a stack of transforms, (n, 3))
        The points in B.

    Raises
    ------
    DataError
        ``A2B`` is not a rigid homogeneous transform (a 3×4 matrix, a scaled or sheared
        rotation block, a last row other than 0 0 0 1), or the points are not (…, 3) finite
        numbers.
    """
    t = check_transform(A2B, name, batch=True)
    expected = "points of shape (3,) or (n, 3)"
    p = as_float_array(points_in_A, points_name, expected)
    if p.ndim not in (1, 2) or p.shape[-1] != 3:
        raise DataError(f"{points_name}: expected {expected}, got shape {p.shape}")
    check_finite(p, points_name, allow_nan=allow_nan)
    if t.ndim == 2:
        return p @ t[:3, :3].T + t[:3, 3]
    if t.ndim != 3 or (p.ndim == 2 and len(p) != len(t)):
        raise DataError(
            f"{name} {t.shape} and {points_name} {p.shape}: expected one transform, or one "
            "transform per point"
        )
    return np.einsum("nij,nj->ni", t[:, :3, :3], np.broadcast_to(p, (len(t), 3))) + t[:, :3, 3]
