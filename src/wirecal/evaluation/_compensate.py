"""Compensation of robot targets with a calibrated model (DESIGN.md §4, paper S13).

A target is a TCP position in the robot base frame, optionally with an orientation: a full
rotation for arms with six or more axes, or a flange yaw about the base z axis for 4-axis
palletizers and SCARAs whose flange stays vertical (the SE4300). Two outputs:

* **corrected axis values** ``q`` — the inverse kinematics of the *calibrated* model at the
  target, solved by damped least squares (:func:`wirecal.kinematics.ik_numeric`) started
  from the *nominal* solution (closed form :func:`~wirecal.kinematics.ik_se4300` for the
  nominal SE4300 structure, otherwise :func:`~wirecal.kinematics.ik_numeric` on the
  nominal model, from given start values or the limit centres). Starting there keeps the
  configuration (elbow, wrist) the controller's own solution has;
* **filtered Cartesian target** — ``FK_nominal(q)``: the target to send to a controller
  that only takes Cartesian targets and solves them with its nominal model, so that the
  controller ends up at ``q``.

When a target gives no orientation, the corrected solution keeps the orientation of the
nominal solution (rotation for ≥ 6 axes, flange yaw for a robot with ≥ 4 axes whose nominal
flange z is vertical at every start pose), so that only the position is corrected; other
robots are solved for position alone, nearest the start values.

Failure is per row, never an exception: ``status`` is that of the calibrated solve
(``ok``, ``unreachable``, ``joint_limits``, ``not_converged``), see
:class:`wirecal.kinematics.IKResult`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, ModelError
from wirecal.kinematics import RobotModel, ik_numeric, ik_se4300, tcp_poses

Array = NDArray[np.float64]
Orientation = Literal["position", "rotation", "yaw"]

#: |z_flange · z_base| above this counts as a vertical flange (yaw targets make sense).
_VERTICAL = 1.0 - 1e-9


@dataclass(frozen=True)
class Compensation:
    """Corrected axis values and filtered Cartesian targets, one row per target (SI units).

    Attributes
    ----------
    q : ndarray, shape (n_targets, n_axes)
        Corrected axis values, IK of the calibrated model [rad; m for prismatic axes]. Valid
        where ``status == 'ok'``; elsewhere the solver's best iterate.
    q_start : ndarray, shape (n_targets, n_axes)
        The nominal solution the calibrated solve started from.
    targets : ndarray, shape (n_targets, 3) — target TCP positions, base frame [m]
    filtered_positions : ndarray, shape (n_targets, 3)
        ``FK_nominal(q)`` TCP positions, base frame [m].
    filtered_rotations : ndarray, shape (n_targets, 3, 3), or None
        ``FK_nominal(q)`` flange orientations (``orientation == 'rotation'``).
    filtered_yaw : ndarray, shape (n_targets,), or None
        Flange yaw of ``FK_nominal(q)`` about the base z axis [rad] (``orientation ==
        'yaw'``).
    orientation : {'position', 'rotation', 'yaw'}
        What the calibrated solve matched besides the position.
    orientation_given : bool
        Whether the orientation came with the targets (else it is the nominal solution's).
    status : ndarray of str, shape (n_targets,)
        ``ok``, ``unreachable``, ``joint_limits`` or ``not_converged``.
    position_error : ndarray, shape (n_targets,)
        Remaining TCP position error of the calibrated model at ``q`` [m].
    orientation_error : ndarray, shape (n_targets,)
        Remaining orientation error [rad] (0 for position-only solves).
    """

    q: Array
    q_start: Array
    targets: Array
    filtered_positions: Array
    filtered_rotations: Array | None
    filtered_yaw: Array | None
    orientation: Orientation
    orientation_given: bool
    status: NDArray[np.str_]
    position_error: Array
    orientation_error: Array

    @property
    def ok(self) -> NDArray[np.bool_]:
        """True where the corrected axis values reach the target within the limits."""
        return self.status == "ok"

    @property
    def shift(self) -> Array:
        """``filtered_positions − targets``: the Cartesian correction, shape (n, 3) [m]."""
        return self.filtered_positions - self.targets


def _yaw(rot: Array) -> Array:
    return np.arctan2(rot[:, 1, 0], rot[:, 0, 0])


def _check_pair(nominal: RobotModel, calibrated: RobotModel) -> None:
    if nominal.axis_names != calibrated.axis_names:
        raise ModelError(
            f"nominal robot {nominal.name!r} has axes {list(nominal.axis_names)} but calibrated "
            f"robot {calibrated.name!r} has {list(calibrated.axis_names)}; compensation needs "
            "the calibrated model of the same robot"
        )


def _check_targets(
    robot: RobotModel, positions: ArrayLike, rotations: ArrayLike | None, yaw: ArrayLike | None
) -> tuple[Array, Array | None, Array | None]:
    p = np.asarray(positions, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise DataError(f"targets: expected shape (n_targets, 3), got {np.shape(positions)}")
    n = p.shape[0]
    bad = ~np.all(np.isfinite(p), axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise DataError(f"targets: row {k}: position is not finite: {p[k].tolist()}")
    if rotations is not None and yaw is not None:
        raise DataError("targets: give either rotations or yaw, not both")
    r = y = None
    if rotations is not None:
        if robot.n_axes < 6:
            raise DataError(
                f"robot {robot.name!r} has {robot.n_axes} axes: a full orientation target "
                "needs at least 6; give a flange yaw instead"
            )
        r = np.asarray(rotations, dtype=float)
        if r.shape != (n, 3, 3):
            raise DataError(f"rotations: expected shape ({n}, 3, 3), got {r.shape}")
        dev = np.abs(r @ np.swapaxes(r, 1, 2) - np.eye(3)).max(axis=(1, 2))
        bad = ~(dev < 1e-6)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise DataError(f"rotations: row {k} is not a rotation matrix (|RRᵀ − I| = {dev[k]})")
    if yaw is not None:
        if robot.n_axes < 4:
            raise DataError(
                f"robot {robot.name!r} has {robot.n_axes} axes: a yaw target needs at least 4"
            )
        y = np.broadcast_to(np.asarray(yaw, dtype=float), (n,)).copy()
        if not np.all(np.isfinite(y)):
            k = int(np.flatnonzero(~np.isfinite(y))[0])
            raise DataError(f"yaw: row {k} is not finite: {y[k]}")
    return p, r, y


def nominal_solution(
    nominal: RobotModel,
    positions: Array,
    *,
    rotations: Array | None = None,
    yaw: Array | None = None,
    q0: ArrayLike | None = None,
    tol: float = 1e-10,
    max_iter: int = 200,
) -> Array:
    """Axis values at which the nominal model reaches the targets: the compensation start.

    The closed form :func:`ik_se4300` for the nominal SE4300 structure (unless ``q0`` is
    given), else :func:`ik_numeric` on the nominal model from ``q0`` or the limit centres.
    Rows the closed form cannot reach get the numeric solver's best iterate, so every row
    is finite. ``ik_numeric`` returns revolute axes within half a turn of ``q0`` (or the limit
    centre).

    Returns
    -------
    ndarray, shape (n_targets, n_axes) [rad or m]
    """
    q = None
    if q0 is None and rotations is None:
        try:
            q = ik_se4300(nominal, positions, yaw).q
        except ModelError:
            q = None
    if q is not None and np.all(np.isfinite(q)):
        return q
    missing = np.ones(positions.shape[0], dtype=bool) if q is None else ~np.isfinite(q).all(1)
    sub = np.flatnonzero(missing)
    q0_rows = None if q0 is None else _rows_of(nominal, q0, positions.shape[0])
    res = ik_numeric(
        nominal,
        positions[sub],
        rotations=None if rotations is None else rotations[sub],
        yaw=None if yaw is None else yaw[sub],
        q0=None if q0_rows is None else q0_rows[sub],
        tol=tol,
        max_iter=max_iter,
    )
    out = np.zeros((positions.shape[0], nominal.n_axes)) if q is None else q.copy()
    out[sub] = res.q  # within half a turn of the start (ik_numeric wraps whole turns)
    return out


def _rows_of(robot: RobotModel, q0: ArrayLike, n: int) -> Array:
    q = robot.check_axes(q0)
    if q.shape[0] == 1:
        q = np.tile(q, (n, 1))
    if q.shape[0] != n:
        raise DataError(f"q0: expected 1 or {n} rows (one per target), got {q.shape[0]}")
    if not np.all(np.isfinite(q)):
        k = int(np.flatnonzero(~np.isfinite(q).all(1))[0])
        raise DataError(f"q0: row {k} is not finite: {q[k].tolist()}")
    return q


def compensate(
    nominal: RobotModel,
    calibrated: RobotModel,
    positions: ArrayLike,
    *,
    rotations: ArrayLike | None = None,
    yaw: ArrayLike | None = None,
    q0: ArrayLike | None = None,
    tol: float = 1e-10,
    max_iter: int = 200,
) -> Compensation:
    """Corrected axis values and filtered Cartesian targets for targets in the base frame.

    Parameters
    ----------
    nominal : RobotModel
        The model the controller uses (start of the solve, FK of the filtered targets).
    calibrated : RobotModel
        The identified model of the same robot (same axes).
    positions : array_like, shape (n_targets, 3)
        Target TCP positions in the base frame [m].
    rotations : array_like, shape (n_targets, 3, 3), optional
        Target flange orientations in the base frame (robots with ≥ 6 axes).
    yaw : array_like, shape (n_targets,), optional
        Target flange yaw about the base z axis [rad] (vertical-flange robots, ≥ 4 axes).
    q0 : array_like, shape (n_targets, n_axes) or (n_axes,), optional
        Start values for the nominal solve, e.g. the taught axis values of the program (they
        fix the configuration of a 6-axis arm).
    tol : float
        IK tolerance on the position [m] and orientation [rad] error.
    max_iter : int
        Iteration cap of each damped least-squares solve.

    Returns
    -------
    Compensation

    Raises
    ------
    DataError
        Targets of the wrong shape, non-finite targets, rotations that are not rotations,
        orientation targets the robot cannot take.
    ModelError
        The two models have different axes.
    """
    _check_pair(nominal, calibrated)
    p, r, y = _check_targets(nominal, positions, rotations, yaw)
    if q0 is not None:
        q0 = _rows_of(nominal, q0, p.shape[0])
    q_start = nominal_solution(nominal, p, rotations=r, yaw=y, q0=q0, tol=tol, max_iter=max_iter)
    given = r is not None or y is not None
    mode: Orientation = "rotation" if r is not None else ("yaw" if y is not None else "position")
    if not given:
        start_rot = tcp_poses(nominal, q_start)[:, :3, :3]
        if nominal.n_axes >= 6:
            mode, r = "rotation", start_rot
        elif nominal.n_axes >= 4 and np.all(np.abs(start_rot[:, 2, 2]) > _VERTICAL):
            mode, y = "yaw", _yaw(start_rot)
    res = ik_numeric(
        calibrated,
        p,
        rotations=r if mode == "rotation" else None,
        yaw=y if mode == "yaw" else None,
        q0=q_start,
        tol=tol,
        max_iter=max_iter,
    )
    filtered = tcp_poses(nominal, res.q)
    return Compensation(
        q=res.q,
        q_start=q_start,
        targets=p,
        filtered_positions=filtered[:, :3, 3],
        filtered_rotations=filtered[:, :3, :3] if mode == "rotation" else None,
        filtered_yaw=_yaw(filtered[:, :3, :3]) if mode == "yaw" else None,
        orientation=mode,
        orientation_given=given,
        status=res.status,
        position_error=res.position_error,
        orientation_error=res.orientation_error,
    )


__all__ = ["Compensation", "compensate", "nominal_solution"]
