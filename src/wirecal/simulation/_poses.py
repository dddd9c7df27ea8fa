"""Pose sampling within axis limits (SI: rad, m)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.kinematics import RobotModel

#: Range used for an unlimited revolute axis when drawing random poses [rad].
UNLIMITED_RANGE = np.pi


def axis_ranges(robot: RobotModel, fraction: float = 1.0) -> NDArray[np.float64]:
    """Sampling ranges per axis, shape (n_axes, 2): the limits shrunk about their centre by
    ``fraction``; unlimited axes get ±π."""
    if not 0.0 < fraction <= 1.0:
        raise DataError(f"fraction must be in (0, 1], got {fraction}")
    lim = robot.limits.copy()
    lim[~np.isfinite(lim[:, 0]), 0] = -UNLIMITED_RANGE
    lim[~np.isfinite(lim[:, 1]), 1] = UNLIMITED_RANGE
    centre = lim.mean(axis=1)
    half = 0.5 * (lim[:, 1] - lim[:, 0]) * fraction
    return np.stack([centre - half, centre + half], axis=1)


def random_poses(
    robot: RobotModel,
    n: int,
    rng: np.random.Generator | None = None,
    *,
    fraction: float = 1.0,
    ranges: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """``n`` axis vectors drawn uniformly within the limits, shape (n, n_axes)."""
    rng = np.random.default_rng() if rng is None else rng
    r = axis_ranges(robot, fraction) if ranges is None else np.asarray(ranges, dtype=float)
    return rng.uniform(r[:, 0], r[:, 1], size=(int(n), robot.n_axes))


def measurable_poses(
    robot: RobotModel,
    rigs,
    n: int,
    rng: np.random.Generator | None = None,
    *,
    fraction: float = 0.9,
    batch: int = 2000,
    max_draws: int = 200_000,
) -> NDArray[np.float64]:
    """``n`` random poses within the limits that every rig in ``rigs`` can measure.

    ``rigs`` is a sequence of :class:`wirecal.measurement.WireRig` (may be empty: then any
    pose within the limits). Raises DataError when too few measurable poses turn up.
    """
    from wirecal.kinematics import tcp_positions
    from wirecal.measurement import rig_measurable

    rng = np.random.default_rng() if rng is None else rng
    found: list[NDArray[np.float64]] = []
    count = drawn = 0
    while count < n:
        if drawn >= max_draws:
            raise DataError(
                f"only {count} of {n} random poses within the axis limits could be measured by "
                f"the rig(s) after {drawn} draws; move the rig or widen its range"
            )
        q = random_poses(robot, batch, rng, fraction=fraction)
        tcp = tcp_positions(robot, q)
        ok = np.ones(batch, dtype=bool)
        for rig in rigs:
            ok &= rig_measurable(rig, tcp)
        found.append(q[ok])
        count += int(ok.sum())
        drawn += batch
    return np.vstack(found)[:n]
