"""Argument checks shared by the public functions of :mod:`wirecal.evaluation`.

Every check raises :class:`~wirecal._errors.DataError` with a one-line message that names
the argument, what was expected and what came; array positions are given as Python indices
(``targets[2]``), 0-based, as a caller indexes them.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.kinematics import RobotModel

Array = NDArray[np.float64]

_KIND = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes", "M": "dates"}


def _shape_text(shape: tuple[int | str | None, ...]) -> str:
    names = iter("nmkl")
    parts = [str(s) if isinstance(s, (int, str)) else next(names) for s in shape]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"


def as_float_array(
    value: object,
    name: str,
    shape: tuple[int | str | None, ...] | None = None,
    *,
    finite: bool = True,
) -> Array:
    """``value`` as a float64 array, checked for type, shape and finiteness.

    Parameters
    ----------
    shape : tuple, optional
        Expected shape; ``None`` entries match any length, ``str`` entries too (they only
        name the dimension in the message, e.g. ``("n_targets", 3)``).
    finite : bool
        Refuse NaN and ±inf (naming the first index that holds one).
    """
    if value is None or isinstance(value, (str, bytes)):
        raise DataError(f"{name}: expected an array of numbers, got {type(value).__name__}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise DataError(
            f"{name}: expected an array of numbers, got a {type(value).__name__} that is not "
            "rectangular"
        ) from None
    if raw.dtype.kind not in "iuf":
        what = _KIND.get(raw.dtype.kind)
        if what is None:
            kinds = sorted({type(v).__name__ for v in raw.ravel()[:50]})
            what = "values of type " + ", ".join(kinds) if kinds else "an empty object array"
        raise DataError(f"{name}: expected numbers, got {what}")
    arr = raw.astype(float)
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            isinstance(s, str) or s is None or arr.shape[k] == s for k, s in enumerate(shape)
        )
        if not ok:
            raise DataError(f"{name}: expected shape {_shape_text(shape)}, got shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        if arr.ndim == 0:
            raise DataError(f"{name}: not finite: {float(arr)}")
        index = int(bad[0])
        row = arr[index]
        got = row.tolist() if np.ndim(row) else float(row)
        raise DataError(f"{name}[{index}] is not finite: {got}")
    return arr


def as_robot(robot: object, name: str) -> RobotModel:
    """``robot`` if it is a :class:`RobotModel`, else a DataError naming what came."""
    if not isinstance(robot, RobotModel):
        raise DataError(f"{name}: expected a RobotModel, got {type(robot).__name__}")
    return robot


def as_axes(robot: RobotModel, q: object, name: str) -> Array:
    """Axis values, shape (n_poses, n_axes) (a 1-D row is one pose), finite."""
    arr = as_float_array(q, name)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != robot.n_axes:
        raise DataError(
            f"{name}: robot {robot.name!r} has {robot.n_axes} axes; expected axis values "
            f"with shape (n_poses, {robot.n_axes}), got shape {np.shape(q)}"
        )
    return arr


def as_positive(value: object, name: str, *, allow_inf: bool = False, unit: str = "") -> float:
    """A real number > 0 (``inf`` only when ``allow_inf``)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise DataError(f"{name}: expected a number, got {type(value).__name__}")
    v = float(value)
    if not (v > 0) or (math.isinf(v) and not allow_inf):
        bound = "a positive number" + (" (or inf)" if allow_inf else "")
        raise DataError(f"{name}: expected {bound}{' ' + unit if unit else ''}, got {v}")
    return v


def as_count(value: object, name: str, minimum: int = 0) -> int:
    """An integer ≥ ``minimum`` (bool refused)."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise DataError(f"{name}: expected an integer, got {type(value).__name__}")
    if int(value) < minimum:
        raise DataError(f"{name}: expected an integer >= {minimum}, got {int(value)}")
    return int(value)


def as_flag(value: object, name: str) -> bool:
    """A bool (numpy bools too); anything else is refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise DataError(f"{name}: expected True or False, got {type(value).__name__}")
    return bool(value)


def as_transform(value: object, name: str) -> Array:
    """A 4 × 4 rigid transform (orthonormal rotation, det +1, last row 0 0 0 1)."""
    t = as_float_array(value, name, (4, 4))
    rot = t[:3, :3]
    if (
        np.abs(rot @ rot.T - np.eye(3)).max() > 1e-6
        or np.linalg.det(rot) < 0
        or np.abs(t[3] - [0, 0, 0, 1]).max() > 1e-12
    ):
        raise DataError(f"{name}: not a rigid transform (rotation part not orthonormal)")
    return t


__all__ = [
    "as_axes",
    "as_count",
    "as_flag",
    "as_float_array",
    "as_positive",
    "as_robot",
    "as_transform",
]
