"""Base-frame registration by the axis-measurement (circle-point) method.

The paper registers its laser-tracker points into the robot base frame "by the axis
measurement method" of its ref. [12] (Wu et al., ICRA 2014): turn axis 1 alone and then
axis 2 alone while the measurement system records a point on the tool; each sweep traces a
circle whose centre line (centre + normal) is the axis line in the measurement frame. The
base frame is then built from the two lines:

* z along axis 1 (oriented by the turning sense: the axis value grows counter-clockwise),
* origin at the foot, on axis 1, of the common normal with axis 2,
* x along the common normal, ``x = z1 × z2 / |z1 × z2|`` (the side of axis 2 is fixed by the
  axis orientations, so it also works where the axes intersect, a1 = 0),
* y = z × x.

Classically this frame is then shifted by the nominal d1 along axis 1 and turned by the
nominal θ1 about it to give the DH frame 0. Here the same construction is applied to the
*nominal* model's tool points at the commanded axis values, which gives that frame in the
robot base frame exactly; ``meas2base = F2base @ inv(F2meas)``. This equals the classical
shift by d1 and θ1 for serial arms, and it also covers coupled axes (on the SE4300 the
parallelogram makes the q2 sweep a circle about a line parallel to, but offset from, joint
2), tool offsets and a non-zero ``robot.base``.

"base" here is the frame of :func:`wirecal.kinematics.tcp_positions` (the robot model's
world frame; equal to DH frame 0 when ``robot.base`` is zero, as for the built-in robots).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, ModelError
from wirecal.evaluation._checks import as_axes, as_robot
from wirecal.geometry import CircleFit, check_int, check_points, fit_circle
from wirecal.kinematics import RobotModel, tcp_positions

Array = NDArray[np.float64]


@dataclass(frozen=True)
class AxisRegistration:
    """Result of :func:`register_by_axes`.

    Attributes
    ----------
    meas2base : ndarray, shape (4, 4) — measurement frame to robot base frame [m]
    frame2meas : ndarray, shape (4, 4) — the axis-built frame F in the measurement frame
    frame2base : ndarray, shape (4, 4) — the same frame F in the base frame (nominal model)
    circles : tuple of 2 CircleFit — fits of the measured sweeps (measurement frame)
    axis_distance : float — distance between the two measured circle axes [m] (for a
        coupled axis such as the SE4300's q2 the circle axis is offset from the joint axis)
    axis_angle : float — angle between the two measured axis directions [rad]
    """

    meas2base: Array
    frame2meas: Array
    frame2base: Array
    circles: tuple[CircleFit, CircleFit]
    axis_distance: float
    axis_angle: float


def check_single_axis_sweep(
    robot: RobotModel, q: ArrayLike, axis: int, label: str, still_tol: float = 1e-6
) -> Array:
    """Validate the axis values of a sweep in which only axis ``axis`` may move.

    Parameters
    ----------
    q : array_like, shape (n_points, n_axes) — axis values of the sweep [rad or m]
    axis : int — index of the moving axis
    label : str — name of the sweep in messages
    still_tol : float — largest change of a non-moving axis from row 0 [rad or m]

    Raises
    ------
    DataError
        Arguments of the wrong type, a row in which another axis changed (naming the row
        and the axes), the axis not moving at all, or non-finite values.
    """
    robot = as_robot(robot, "robot")
    if not isinstance(label, str):
        raise DataError(f"label: expected a text, got {type(label).__name__}")
    axis = check_int(axis, f"{label}: axis", lo=0)
    if axis >= robot.n_axes:
        raise DataError(f"{label}: axis {axis} is not an axis index of robot {robot.name!r}")
    still_tol = _tolerance(still_tol, f"{label}: still_tol")
    qa = as_axes(robot, q, f"{label}: axis values")
    names = robot.axis_names
    moved = np.abs(qa - qa[0]) > still_tol  # (n, n_axes)
    others = moved.copy()
    others[:, axis] = False
    if others.any():
        row = int(np.flatnonzero(others.any(axis=1))[0])
        which = [names[k] for k in np.flatnonzero(moved[row] | (np.arange(len(names)) == axis))]
        raise DataError(
            f"{label}: row {row} moves {' and '.join(which)}; only {names[axis]} may move "
            f"(other axes must stay within {still_tol:g} of row 0)"
        )
    if np.ptp(qa[:, axis]) <= still_tol:
        raise DataError(f"{label}: axis {names[axis]} does not move")
    return qa


def _tolerance(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise DataError(f"{name}: expected a number, got {type(value).__name__}")
    v = float(value)
    if not (0 <= v < np.inf):
        raise DataError(f"{name}: expected a finite number >= 0, got {v}")
    return v


def _frame_from_axes(c1: CircleFit, c2: CircleFit, label: str) -> tuple[Array, float, float]:
    """Frame F (z = axis 1, x = common normal towards axis 2, origin on axis 1)."""
    z1, z2 = c1.normal, c2.normal
    cross = np.cross(z1, z2)
    sin_angle = float(np.linalg.norm(cross))
    angle = float(np.arctan2(sin_angle, z1 @ z2))
    if sin_angle < 1e-6:
        raise DataError(
            f"{label}: the two axes are parallel (angle {np.degrees(angle):.4g} deg); "
            "the common normal is not defined"
        )
    x = cross / sin_angle
    # Closest point on line 1 to line 2: p1 + s z1 with (p2 − p1 − s z1 + t z2) ⟂ z1, z2.
    w = c2.centre - c1.centre
    b = z1 @ z2
    s = (w @ z1 - b * (w @ z2)) / (1.0 - b * b)
    t = (b * (w @ z1) - w @ z2) / (1.0 - b * b)
    origin = c1.centre + s * z1
    distance = float(np.linalg.norm(c2.centre + t * z2 - origin))
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 1], frame[:3, 2], frame[:3, 3] = x, np.cross(z1, x), z1, origin
    return frame, distance, angle


def _sorted_sweep(q: Array, points: Array, axis: int) -> tuple[Array, Array]:
    # The circle normal follows the order of the points: sort by the moving axis so that it
    # points along the positive turning sense of the axis.
    order = np.argsort(q[:, axis], kind="stable")
    return q[order], points[order]


def register_by_axes(
    robot: RobotModel,
    q_sweep1: ArrayLike,
    points1_in_meas: ArrayLike,
    q_sweep2: ArrayLike,
    points2_in_meas: ArrayLike,
    *,
    axes: tuple[int, int] = (0, 1),
    still_tol: float = 1e-6,
) -> AxisRegistration:
    """``meas2base`` from two single-axis sweeps measured in the measurement frame.

    Parameters
    ----------
    robot : RobotModel
        The nominal model; its tool point must be the measured point (e.g. the tracker
        reflector) and the swept axes must be revolute.
    q_sweep1 : array_like, shape (n1, n_axes) — commanded axis values of the first sweep,
        in which only axis ``axes[0]`` moves [rad]
    points1_in_meas : array_like, shape (n1, 3) — measured points of that sweep [m]
    q_sweep2, points2_in_meas : the same for the sweep of axis ``axes[1]``
    axes : (int, int) — indices of the two swept axes (default axis 1 and axis 2)
    still_tol : float — tolerance for "not moving" on the other axes [rad or m]

    Returns
    -------
    AxisRegistration

    Raises
    ------
    DataError
        Arguments of the wrong type, bad shapes, non-finite values, a sweep row where
        another axis moved, fewer than 3 points, collinear sweep points, parallel axes.
    ModelError
        A swept axis is not revolute.
    """
    robot = as_robot(robot, "robot")
    if not isinstance(axes, (tuple, list)) or len(axes) != 2:
        raise DataError(f"axes: expected two axis indices, got {axes!r}")
    axes = (check_int(axes[0], "axes[0]", lo=0), check_int(axes[1], "axes[1]", lo=0))
    still_tol = _tolerance(still_tol, "still_tol")
    results = []
    for k, (q, pts) in enumerate(((q_sweep1, points1_in_meas), (q_sweep2, points2_in_meas))):
        axis = axes[k]
        if not 0 <= axis < robot.n_axes:
            raise ModelError(f"axes[{k}] = {axis} is not an axis index of robot {robot.name!r}")
        if not robot.revolute_axes[axis]:
            raise ModelError(
                f"axis {robot.axis_names[axis]} is not revolute; the circle method needs "
                "revolute axes"
            )
        label = f"sweep of axis {robot.axis_names[axis]}"
        qa = check_single_axis_sweep(robot, q, axis, label, still_tol)
        p = check_points(pts, f"{label}: points", 3)
        if p.shape[0] != qa.shape[0]:
            raise DataError(f"{label}: {qa.shape[0]} rows of axis values but {p.shape[0]} points")
        results.append(_sorted_sweep(qa, p, axis))
    (q1, p1), (q2, p2) = results
    meas_circles = (fit_circle(p1), fit_circle(p2))
    frame2meas, distance, angle = _frame_from_axes(*meas_circles, "measured sweeps")
    model_circles = (fit_circle(tcp_positions(robot, q1)), fit_circle(tcp_positions(robot, q2)))
    frame2base, _, _ = _frame_from_axes(*model_circles, "nominal model sweeps")
    meas2frame = np.eye(4)
    meas2frame[:3, :3] = frame2meas[:3, :3].T
    meas2frame[:3, 3] = -frame2meas[:3, :3].T @ frame2meas[:3, 3]
    return AxisRegistration(
        frame2base @ meas2frame, frame2meas, frame2base, meas_circles, distance, angle
    )


__all__ = ["AxisRegistration", "check_single_axis_sweep", "register_by_axes"]
