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

Array = NDArray[np.float64]


def rot_x(angle: ArrayLike) -> Array:
    """Rotation matrices about x, shape ``angle.shape + (3, 3)``; angle in radians."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1] = c
    out[..., 1, 2] = -s
    out[..., 2, 1] = s
    out[..., 2, 2] = c
    return out


def rot_y(angle: ArrayLike) -> Array:
    """Rotation matrices about y, shape ``angle.shape + (3, 3)``; angle in radians."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., 1, 1] = 1.0
    out[..., 0, 0] = c
    out[..., 0, 2] = s
    out[..., 2, 0] = -s
    out[..., 2, 2] = c
    return out


def rot_z(angle: ArrayLike) -> Array:
    """Rotation matrices about z, shape ``angle.shape + (3, 3)``; angle in radians."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., 2, 2] = 1.0
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    return out


def matrix_from_euler_zyx(rx: ArrayLike, ry: ArrayLike, rz: ArrayLike) -> Array:
    """``Rz(rz) Ry(ry) Rx(rx)``, the rotation part of every 6-vector pose in wirecal files."""
    return rot_z(rz) @ rot_y(ry) @ rot_x(rx)


def transform_from_rotation_translation(rotation: ArrayLike, translation: ArrayLike) -> Array:
    """Stack rotations ``(..., 3, 3)`` and translations ``(..., 3)`` into ``(..., 4, 4)``."""
    r = np.asarray(rotation, dtype=float)
    t = np.asarray(translation, dtype=float)
    shape = np.broadcast_shapes(r.shape[:-2], t.shape[:-1])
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
    p = np.asarray(pose, dtype=float)
    if p.shape[-1:] != (6,):
        raise DataError(f"Expected pose with 6 values [x, y, z, rx, ry, rz], got shape {p.shape}")
    rotation = matrix_from_euler_zyx(p[..., 3], p[..., 4], p[..., 5])
    return transform_from_rotation_translation(rotation, p[..., :3])


def pose_from_transform(transform: ArrayLike) -> Array:
    """Inverse of :func:`transform_from_pose`: ``(..., 4, 4)`` -> ``(..., 6)`` [m, rad].

    At the gimbal lock (ry = ±90°) rx is set to 0 and rz absorbs the rotation.
    """
    t = np.asarray(transform, dtype=float)
    if t.shape[-2:] != (4, 4):
        raise DataError(
            f"Expected homogeneous transformation matrix with shape (4, 4), got shape {t.shape}"
        )
    r = t[..., :3, :3]
    ry = np.arctan2(-r[..., 2, 0], np.hypot(r[..., 0, 0], r[..., 1, 0]))
    rz = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    rx = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    lock = np.hypot(r[..., 0, 0], r[..., 1, 0]) < 1e-12
    rx = np.where(lock, 0.0, rx)
    rz = np.where(lock, np.arctan2(-r[..., 0, 1], r[..., 1, 1]), rz)
    return np.concatenate([t[..., :3, 3], np.stack([rx, ry, rz], axis=-1)], axis=-1)
