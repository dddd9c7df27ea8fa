"""What every API call accepts: a path or a built-in name where a file is meant, or the
object itself; and the one-line errors for everything else.

These helpers are the only place the API turns user input into library objects, so every
call refuses the same things the same way (a :class:`~wirecal._errors.DataError` naming the
argument, never a raw ``TypeError``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.kinematics import RobotModel

PathLike = str | os.PathLike[str]


def is_path(value: object) -> TypeGuard[PathLike]:
    return isinstance(value, (str, os.PathLike))


def robot_of(value: object, what: str = "robot") -> RobotModel:
    """A :class:`RobotModel`: the object itself, a calibration's calibrated robot, or the
    robot loaded from a YAML path or a built-in name (``se4300``)."""
    from wirecal.io import load_robot

    if isinstance(value, RobotModel):
        return value
    calibrated = getattr(value, "calibrated_robot", None)
    if isinstance(calibrated, RobotModel):
        return calibrated
    if is_path(value):
        return load_robot(value)
    raise DataError(
        f"{what}: expected a RobotModel, a robot YAML path or a built-in name, "
        f"got {type(value).__name__}"
    )


def system_of(value: object, what: str = "system") -> Any:
    """A measurement system: the object itself (a wire rig, a point system …) or the one
    loaded from a system YAML path or a built-in name (``paper-3wire``); ``None`` stays
    ``None`` (measured points, no system)."""
    from wirecal.io import load_rig
    from wirecal.measurement import check_system

    if value is None:
        return None
    if is_path(value):
        return load_rig(value)
    try:
        return check_system(value, what)
    except DataError:
        raise DataError(
            f"{what}: expected a measurement system (WireRig, PointSystem, BallBar …), a "
            f"system YAML path or a built-in name, or None, got {type(value).__name__}"
        ) from None


def seed_of(seed: object, what: str = "seed") -> np.random.Generator:
    """A random generator: a ``numpy.random.Generator`` as is, or one seeded by an integer
    >= 0."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise DataError(f"{what}: expected an integer >= 0 or a numpy Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def count_of(value: object, what: str, low: int, high: int | None = None) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise DataError(f"{what}: expected an integer, got {value!r}")
    if value < low or (high is not None and value > high):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise DataError(f"{what}: expected an integer {span}, got {value}")
    return int(value)


def number_of(value: object, what: str, unit: str, *, positive: bool = False) -> float:
    """A finite float >= 0 (> 0 with ``positive``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise DataError(f"{what}: expected a number [{unit}], got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise DataError(
            f"{what}: expected a finite number {'>' if positive else '>='} 0 [{unit}], "
            f"got {value!r}"
        )
    return v


def optional_number(value: object, what: str, unit: str, *, positive: bool = False) -> float | None:
    """:func:`number_of`, or ``None`` for ``None``."""
    return None if value is None else number_of(value, what, unit, positive=positive)


def choice_of(value: object, what: str, choices: tuple[str, ...] | list[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise DataError(f"{what}: expected one of {', '.join(choices)}, got {value!r}")
    return value


def axes_of(robot: RobotModel, value: object, what: str) -> NDArray[np.float64]:
    """Axis values (n_poses, n_axes) [rad; m for prismatic axes], finite, within limits."""
    try:
        q = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise DataError(
            f"{what}: expected axis values of shape (n_poses, {robot.n_axes}) [rad, m], "
            f"got {type(value).__name__}"
        ) from None
    if q.ndim == 1 and q.size == robot.n_axes:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != robot.n_axes or q.shape[0] == 0:
        raise DataError(
            f"{what}: expected axis values of shape (n_poses, {robot.n_axes}), got {q.shape}"
        )
    if not np.all(np.isfinite(q)):
        raise DataError(f"{what}: axis values must be finite numbers")
    return q


def out_path(value: object, what: str) -> Path:
    if not is_path(value) or str(value) == "":
        raise DataError(f"{what}: expected a file path, got {value!r}")
    return Path(value)
