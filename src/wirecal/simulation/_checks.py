"""Argument checks of the simulation API: wrong types and NaN/inf are :class:`DataError`
(issue 13.10), with the argument's name, before any work."""

from __future__ import annotations

import math
from collections.abc import Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np

from wirecal._errors import DataError
from wirecal.kinematics import RobotModel
from wirecal.measurement import MeasurementSystem, WireNoise, check_system


def _type_name(value: Any) -> str:
    return type(value).__name__


def robot_arg(value: Any, name: str = "robot") -> RobotModel:
    if not isinstance(value, RobotModel):
        raise DataError(f"{name}: expected a RobotModel, got {_type_name(value)}")
    return value


def rig_arg(value: Any, name: str = "rig") -> MeasurementSystem:
    return check_system(value, name)


def noise_arg(value: Any, name: str = "noise") -> WireNoise | None:
    if value is not None and not isinstance(value, WireNoise):
        raise DataError(f"{name}: expected a WireNoise or None, got {_type_name(value)}")
    return value


def rng_arg(value: Any, name: str = "rng") -> np.random.Generator:
    if value is None:
        return np.random.default_rng()
    if not isinstance(value, np.random.Generator):
        raise DataError(
            f"{name}: expected a numpy.random.Generator or None, got {_type_name(value)}"
        )
    return value


def count_arg(value: Any, name: str, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise DataError(f"{name}: expected an integer, got {value!r}")
    if value < minimum:
        raise DataError(f"{name}: expected an integer >= {minimum}, got {value}")
    return int(value)


def number_arg(value: Any, name: str, unit: str = "", *, minimum: float | None = 0.0) -> float:
    """A finite real number (>= ``minimum`` unless it is None)."""
    suffix = f" [{unit}]" if unit else ""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise DataError(f"{name}: expected a finite number{suffix}, got {value!r}")
    if minimum is not None and value < minimum:
        raise DataError(f"{name}: expected a number >= {minimum:g}{suffix}, got {value!r}")
    return float(value)


def vector_arg(value: Any, name: str, length: int, unit: str = "") -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name}: expected {length} numbers, got {value!r}") from None
    if v.shape != (length,) or not np.all(np.isfinite(v)):
        suffix = f" [{unit}]" if unit else ""
        raise DataError(f"{name}: expected {length} finite numbers{suffix}, got {value!r}")
    return v


def axes_arg(robot: RobotModel, value: Any, name: str) -> np.ndarray:
    """Axis values, shape (n, n_axes), finite numbers [rad or m]."""
    try:
        q = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name}: expected an array of axis values, got {value!r}") from None
    if q.ndim != 2 or q.shape[1] != robot.n_axes:
        raise DataError(
            f"{name}: expected shape (n_poses, {robot.n_axes}) for the axes of "
            f"{robot.name!r}, got {q.shape}"
        )
    if not np.all(np.isfinite(q)):
        i = int(np.flatnonzero(~np.all(np.isfinite(q), axis=1))[0])
        raise DataError(f"{name}: pose {i}: expected finite axis values, got {q[i].tolist()}")
    return q


def values_arg(value: Any, name: str) -> dict[str, float]:
    """A mapping of parameter names to finite numbers (SI)."""
    if not isinstance(value, Mapping):
        raise DataError(f"{name}: expected a mapping of parameter names to numbers")
    out = {}
    for key, v in value.items():
        if not isinstance(key, str):
            raise DataError(f"{name}: expected parameter names (str) as keys, got {key!r}")
        out[key] = number_arg(v, f"{name}[{key!r}]", minimum=None)
    return out
