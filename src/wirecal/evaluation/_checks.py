"""Argument checks of :mod:`wirecal.evaluation` that know about robots.

Arrays, points, numbers and transforms are checked with the one set of checkers in
:mod:`wirecal.geometry` (``check_array``, ``check_points``, ``check_int``, ``check_scalar``,
``check_transform``); this module adds only what needs a :class:`RobotModel` or a flag.
Every check raises :class:`~wirecal._errors.DataError` with a one-line message that names
the argument, what was expected and what came.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import check_array, check_instance
from wirecal.kinematics import RobotModel

Array = NDArray[np.float64]


def as_robot(robot: object, name: str) -> RobotModel:
    """``robot`` if it is a :class:`RobotModel`, else a DataError naming what came."""
    return check_instance(robot, RobotModel, name)


def as_axes(robot: RobotModel, q: ArrayLike, name: str) -> Array:
    """Axis values, shape (n_poses, n_axes) (a 1-D row is one pose), finite."""
    arr = check_array(q, name)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != robot.n_axes:
        raise DataError(
            f"{name}: robot {robot.name!r} has {robot.n_axes} axes; expected axis values "
            f"with shape (n_poses, {robot.n_axes}), got shape {np.shape(q)}"
        )
    return arr


def as_flag(value: object, name: str) -> bool:
    """A bool (numpy bools too); anything else is refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise DataError(f"{name}: expected True or False, got {type(value).__name__}")
    return bool(value)


__all__ = ["as_axes", "as_flag", "as_robot"]
