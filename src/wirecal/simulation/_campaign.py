"""Virtual measurement campaigns: a true robot and a true instrument produce data in the
standard form (one row per reading, ``point`` ids for repeated readings, ``split``), so every
downstream step runs on it exactly as on real data.

The robot attains each commanded pose within its repeatability sphere (a new draw at every
visit); wires of one multiplexed sensor are read on separate visits; the sensor adds its
noise; a laser tracker adds Gaussian noise per coordinate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import transform_from_pose
from wirecal.kinematics import RobotModel, tcp_positions
from wirecal.measurement import WireNoise, WireRig, points_in_sphere, simulate_readings
from wirecal.simulation._checks import (
    axes_arg,
    count_arg,
    noise_arg,
    number_arg,
    rig_arg,
    rng_arg,
    robot_arg,
    vector_arg,
)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SimulatedData:
    """Rows of a simulated campaign (SI units).

    Attributes
    ----------
    q : ndarray, shape (n_rows, n_axes) — commanded axis values
    point_ids : ndarray of int, shape (n_rows,) — the pose each row repeats
    split : ndarray of str, shape (n_rows,) — 'calibration' or 'validation'
    readings : ndarray, shape (n_rows, n_wires) or None — wire readings [m], NaN = not read
    points : ndarray, shape (n_rows, 3) or None — tracker points in the tracker frame [m]
    wire_names : tuple of str
    true_tcp : ndarray, shape (n_points, 3) — true commanded TCP per point id [m]
    """

    q: Array
    point_ids: NDArray[np.int_]
    split: NDArray[np.str_]
    readings: Array | None
    points: Array | None
    wire_names: tuple[str, ...]
    true_tcp: Array

    def rows(self, split: str) -> NDArray[np.bool_]:
        return self.split == split


def _layout(robot: RobotModel, q_cal: ArrayLike, q_val: ArrayLike | None, repeats: int):
    """All poses (calibration first), the point id and split of every row (repeat-major),
    and the true TCP per pose."""
    robot_arg(robot, "true_robot")
    count_arg(repeats, "repeats", 1)
    qc = robot.check_axes(axes_arg(robot, q_cal, "q_cal"))
    qv = (
        np.zeros((0, qc.shape[1]))
        if q_val is None
        else robot.check_axes(axes_arg(robot, q_val, "q_val"))
    )
    q_all = np.vstack([qc, qv])
    ids = np.tile(np.arange(q_all.shape[0]), repeats)
    split = np.where(ids < qc.shape[0], "calibration", "validation")
    return q_all, ids, split, tcp_positions(robot, q_all)


def simulate_wire_data(
    true_robot: RobotModel,
    true_rig: WireRig,
    q_cal: ArrayLike,
    q_val: ArrayLike | None = None,
    *,
    noise: WireNoise | None = None,
    repeatability: float = 0.0,
    repeats: int = 1,
    rng: np.random.Generator | None = None,
) -> SimulatedData:
    """Wire readings of ``true_rig`` at the poses, ``repeats`` rows per pose.

    Row order: repeat-major (all poses once, then again …), calibration poses first.
    """
    gen = rng_arg(rng)
    rig_arg(true_rig, "true_rig")
    noise_arg(noise)
    number_arg(repeatability, "repeatability", "m")
    q_all, ids, split, tcp = _layout(true_robot, q_cal, q_val, repeats)
    blocks = [
        simulate_readings(
            true_rig, tcp, noise=noise, repeatability=repeatability, n_repeats=1, rng=gen
        )
        for _ in range(repeats)
    ]
    return SimulatedData(
        q=q_all[ids],
        point_ids=ids,
        split=split,
        readings=np.vstack(blocks),
        points=None,
        wire_names=true_rig.reading_names,
        true_tcp=tcp,
    )


def simulate_tracker_data(
    true_robot: RobotModel,
    q_cal: ArrayLike,
    q_val: ArrayLike | None = None,
    *,
    tracker2base: ArrayLike = (0.0,) * 6,
    sigma: float = 0.0,
    repeatability: float = 0.0,
    repeats: int = 1,
    rng: np.random.Generator | None = None,
) -> SimulatedData:
    """Laser-tracker points (tracker frame) of the attained TCP, ``repeats`` rows per pose."""
    gen = rng_arg(rng)
    tracker2base = vector_arg(tracker2base, "tracker2base", 6, "m, rad")
    number_arg(sigma, "sigma", "m")
    number_arg(repeatability, "repeatability", "m")
    q_all, ids, split, tcp = _layout(true_robot, q_cal, q_val, repeats)
    attained = points_in_sphere(tcp, repeatability, repeats, gen)  # (n, repeats, 3)
    attained = np.swapaxes(attained, 0, 1).reshape(-1, 3)  # repeat-major like ids
    t = transform_from_pose(tracker2base)
    in_tracker = (attained - t[:3, 3]) @ t[:3, :3]
    in_tracker = in_tracker + gen.normal(size=in_tracker.shape) * sigma
    return SimulatedData(
        q=q_all[ids],
        point_ids=ids,
        split=split,
        readings=None,
        points=in_tracker,
        wire_names=(),
        true_tcp=tcp,
    )


def average_rows(data: SimulatedData) -> tuple[Array, Array | None, Array | None, NDArray]:
    """Per point id: axis values, NaN-mean readings and mean points (the paper's averaging).

    Returns ``(q, readings, points, split)`` with one row per point id in id order.
    """
    if not isinstance(data, SimulatedData):
        raise DataError(f"data: expected SimulatedData, got {type(data).__name__}")
    ids = data.point_ids
    n = int(ids.max()) + 1
    q = np.zeros((n, data.q.shape[1]))
    q[ids] = data.q
    split = np.empty(n, dtype=data.split.dtype)
    split[ids] = data.split
    readings = points = None
    if data.readings is not None:
        ok = np.isfinite(data.readings)
        sums = np.zeros((n, data.readings.shape[1]))
        counts = np.zeros_like(sums)
        np.add.at(sums, ids, np.where(ok, data.readings, 0.0))
        np.add.at(counts, ids, ok)
        with np.errstate(invalid="ignore", divide="ignore"):
            readings = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    if data.points is not None:
        sums = np.zeros((n, 3))
        np.add.at(sums, ids, data.points)
        points = sums / np.bincount(ids, minlength=n)[:, None]
    return q, readings, points, split
