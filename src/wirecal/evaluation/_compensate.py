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

**Limits.** A calibration corrects a robot by millimetres and tenths of a degree; a
correction of centimetres means the calibrated model is wrong (a frame or tool absorbed
into the robot, bad data), and sending it to a robot is dangerous. So each row's
correction — ``|filtered − target|`` in position and, where the orientation is matched,
the rotation angle between the filtered and the target orientation — is compared with
``max_correction`` (default 10 mm) and ``max_angle_correction`` (default 1°), and the
corrected axis values with the robot's axis limits. Rows over a limit are *refused*.

Failure is per row, never an exception: ``status`` is ``ok``; one of the solver's
(``unreachable``, ``not_converged``, see :class:`wirecal.kinematics.IKResult`); or a refusal,
``joint_limits`` (the corrected axis values lie outside the axis limits) or
``correction_too_large``. :meth:`Compensation.check` turns refusals into a
:class:`~wirecal._errors.DataError` for callers that must not go on.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, ModelError
from wirecal.evaluation._checks import as_axes, as_flag, as_robot
from wirecal.evaluation._compensation import (
    DEFAULT_MAX_ANGLE_CORRECTION,
    DEFAULT_MAX_CORRECTION,
    Compensation,
    Orientation,
    calibration_plausibility,
)
from wirecal.geometry import check_array, check_int, check_scalar
from wirecal.kinematics import RobotModel, ik_numeric, ik_se4300, tcp_poses

Array = NDArray[np.float64]

#: |z_flange · z_base| above this counts as a vertical flange (yaw targets make sense).
_VERTICAL = 1.0 - 1e-9


def _yaw(rot: Array) -> Array:
    return np.arctan2(rot[:, 1, 0], rot[:, 0, 0])


def _angle(a: Array, b: Array) -> Array:
    """Rotation angle from each ``a`` to ``b``, both (n, 3, 3) [rad] (robust near 0 and π)."""
    r = np.swapaxes(a, 1, 2) @ b
    cos = (np.trace(r, axis1=1, axis2=2) - 1.0) / 2.0
    vee = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], 1)
    return np.arctan2(np.linalg.norm(vee, axis=1) / 2.0, cos)


def _check_pair(nominal: object, calibrated: object) -> tuple[RobotModel, RobotModel]:
    nom = as_robot(nominal, "nominal")
    cal = as_robot(calibrated, "calibrated")
    if nom.axis_names != cal.axis_names:
        raise ModelError(
            f"nominal robot {nom.name!r} has axes {list(nom.axis_names)} but calibrated "
            f"robot {cal.name!r} has {list(cal.axis_names)}; compensation needs "
            "the calibrated model of the same robot"
        )
    return nom, cal


def _check_targets(
    robot: RobotModel, positions: ArrayLike, rotations: ArrayLike | None, yaw: ArrayLike | None
) -> tuple[Array, Array | None, Array | None]:
    p = check_array(positions, "targets")
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
        raise DataError(f"targets: expected shape (n_targets, 3), got {np.shape(positions)}")
    n = p.shape[0]
    if rotations is not None and yaw is not None:
        raise DataError("targets: give either rotations or yaw, not both")
    r = y = None
    if rotations is not None:
        if robot.n_axes < 6:
            raise DataError(
                f"robot {robot.name!r} has {robot.n_axes} axes: a full orientation target "
                "needs at least 6; give a flange yaw instead"
            )
        r = check_array(rotations, "rotations")
        if r.shape != (n, 3, 3):
            raise DataError(f"rotations: expected shape ({n}, 3, 3), got {r.shape}")
        dev = np.abs(r @ np.swapaxes(r, 1, 2) - np.eye(3)).max(axis=(1, 2))
        bad = ~(dev < 1e-6) | (np.linalg.det(r) < 0)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise DataError(
                f"rotations[{k}] is not a rotation matrix (|RRᵀ − I| = {dev[k]:.3g}, "
                f"det {np.linalg.det(r[k]):.3g})"
            )
    if yaw is not None:
        if robot.n_axes < 4:
            raise DataError(
                f"robot {robot.name!r} has {robot.n_axes} axes: a yaw target needs at least 4"
            )
        y0 = check_array(yaw, "yaw")
        if y0.ndim > 1 or y0.size not in (1, n):
            raise DataError(f"yaw: expected one value or shape ({n},), got shape {y0.shape}")
        y = np.broadcast_to(y0.ravel(), (n,)).copy()
    return p, r, y


def _check_solver(tol: object, max_iter: object) -> tuple[float, int]:
    return check_scalar(tol, "tol", lo=0.0, lo_open=True), check_int(max_iter, "max_iter", lo=1)


def nominal_solution(
    nominal: RobotModel,
    positions: ArrayLike,
    *,
    rotations: ArrayLike | None = None,
    yaw: ArrayLike | None = None,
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

    Raises
    ------
    DataError
        Not a robot, targets/rotations/yaw/q0 of the wrong type or shape or not finite.
    """
    nom = as_robot(nominal, "nominal")
    p, r, y = _check_targets(nom, positions, rotations, yaw)
    q0_rows = None if q0 is None else _rows_of(nom, q0, p.shape[0])
    tol_, iters = _check_solver(tol, max_iter)
    return _nominal_solution(nom, p, r, y, q0_rows, tol_, iters)


def _nominal_solution(
    nominal: RobotModel,
    positions: Array,
    rotations: Array | None,
    yaw: Array | None,
    q0: Array | None,
    tol: float,
    max_iter: int,
) -> Array:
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
    res = ik_numeric(
        nominal,
        positions[sub],
        rotations=None if rotations is None else rotations[sub],
        yaw=None if yaw is None else yaw[sub],
        q0=None if q0 is None else q0[sub],
        tol=tol,
        max_iter=max_iter,
    )
    out = np.zeros((positions.shape[0], nominal.n_axes)) if q is None else q.copy()
    out[sub] = res.q  # within half a turn of the start (ik_numeric wraps whole turns)
    return out


def _rows_of(robot: RobotModel, q0: ArrayLike, n: int) -> Array:
    q = as_axes(robot, q0, "q0")
    if q.shape[0] == 1:
        q = np.tile(q, (n, 1))
    if q.shape[0] != n:
        raise DataError(f"q0: expected 1 or {n} rows (one per target), got {q.shape[0]}")
    return q


def _status(
    ik_status: NDArray[np.str_],
    within: NDArray[np.bool_],
    correction: Array,
    angle: Array,
    max_correction: float,
    max_angle: float,
    allow_out_of_limits: bool,
) -> NDArray[np.str_]:
    status = np.asarray(ik_status).astype("<U20")
    converged = np.isin(status, ("ok", "joint_limits"))
    status[converged] = "ok"
    if not allow_out_of_limits:
        status[converged & ~within] = "joint_limits"
    too_large = converged & ((correction > max_correction) | (angle > max_angle))
    status[too_large & (status == "ok")] = "correction_too_large"
    return status


def compensate(
    nominal: RobotModel,
    calibrated: RobotModel,
    positions: ArrayLike,
    *,
    rotations: ArrayLike | None = None,
    yaw: ArrayLike | None = None,
    q0: ArrayLike | None = None,
    max_correction: float = DEFAULT_MAX_CORRECTION,
    max_angle_correction: float = DEFAULT_MAX_ANGLE_CORRECTION,
    allow_out_of_limits: bool = False,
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
    max_correction : float
        Largest position correction ``|filtered − target|`` accepted [m] (default 10 mm;
        ``math.inf`` accepts any); larger ones get status ``correction_too_large``.
    max_angle_correction : float
        Largest orientation correction accepted [rad] (default 1°; ``math.inf`` accepts any).
    allow_out_of_limits : bool
        Accept corrected axis values outside the axis limits (status ``ok``, with
        ``within_limits`` false) instead of refusing them (status ``joint_limits``).
    tol : float
        IK tolerance on the position [m] and orientation [rad] error.
    max_iter : int
        Iteration cap of each damped least-squares solve.

    Returns
    -------
    Compensation
        Call :meth:`Compensation.check` to refuse the whole set when any row was refused.

    Raises
    ------
    DataError
        Arguments of the wrong type, targets of the wrong shape, non-finite targets,
        rotations that are not rotations, orientation targets the robot cannot take, limits
        that are not positive numbers.
    ModelError
        The two models have different axes.
    """
    nom, cal = _check_pair(nominal, calibrated)
    p, r, y = _check_targets(nom, positions, rotations, yaw)
    q0_rows = None if q0 is None else _rows_of(nom, q0, p.shape[0])
    limit = check_scalar(
        max_correction, "max_correction", lo=0.0, lo_open=True, allow_inf=True, unit="m"
    )
    limit_angle = check_scalar(
        max_angle_correction,
        "max_angle_correction",
        lo=0.0,
        lo_open=True,
        allow_inf=True,
        unit="rad",
    )
    allow = as_flag(allow_out_of_limits, "allow_out_of_limits")
    tol_, iters = _check_solver(tol, max_iter)
    q_start = _nominal_solution(nom, p, r, y, q0_rows, tol_, iters)
    given = r is not None or y is not None
    mode: Orientation = "rotation" if r is not None else ("yaw" if y is not None else "position")
    if not given:
        start_rot = tcp_poses(nom, q_start)[:, :3, :3]
        if nom.n_axes >= 6:
            mode, r = "rotation", start_rot
        elif nom.n_axes >= 4 and np.all(np.abs(start_rot[:, 2, 2]) > _VERTICAL):
            mode, y = "yaw", _yaw(start_rot)
    res = ik_numeric(
        cal,
        p,
        rotations=r if mode == "rotation" else None,
        yaw=y if mode == "yaw" else None,
        q0=q_start,
        tol=tol_,
        max_iter=iters,
    )
    filtered = tcp_poses(nom, res.q)
    correction = np.linalg.norm(filtered[:, :3, 3] - p, axis=1)
    if mode == "rotation" and r is not None:
        angle = _angle(r, filtered[:, :3, :3])
    elif mode == "yaw" and y is not None:
        angle = np.abs(np.angle(np.exp(1j * (_yaw(filtered[:, :3, :3]) - y))))
    else:
        angle = np.zeros(p.shape[0])
    within = cal.within_limits(res.q)
    status = _status(res.status, within, correction, angle, limit, limit_angle, allow)
    return Compensation(
        q=res.q,
        q_start=q_start,
        targets=p,
        filtered_positions=filtered[:, :3, 3],
        filtered_rotations=filtered[:, :3, :3] if mode == "rotation" else None,
        filtered_yaw=_yaw(filtered[:, :3, :3]) if mode == "yaw" else None,
        orientation=mode,
        orientation_given=given,
        status=status,
        position_error=res.position_error,
        orientation_error=res.orientation_error,
        ik_status=res.status,
        correction=correction,
        angle_correction=angle,
        within_limits=within,
        max_correction=limit,
        max_angle_correction=limit_angle,
        plausibility=calibration_plausibility(cal),
    )


__all__ = [
    "DEFAULT_MAX_ANGLE_CORRECTION",
    "DEFAULT_MAX_CORRECTION",
    "Compensation",
    "calibration_plausibility",
    "compensate",
    "nominal_solution",
]
