"""Validation of a calibration on poses not used for fitting: position and distance errors
of the nominal and the calibrated model against measured points, before and after.

Models that cannot see the measurement frame (the distance models) are compared after the
best-fit rigid transform of the measured points onto each model's points, which is stated
in the result (``registration``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.evaluation._stats import ErrorStats, distance_errors, error_stats
from wirecal.geometry import check_transform, fit_rigid_transform
from wirecal.kinematics import RobotModel, tcp_positions

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Validation:
    """Per-pose errors [m] of the nominal (before) and calibrated (after) model.

    Attributes
    ----------
    position_before, position_after : ndarray, shape (n_poses,)
        ``|FK(q) − p_measured|`` in the base frame.
    distance_before, distance_after : ndarray, shape (n_pairs,)
        ``|L_measured − L_model|`` over the pairs.
    registration : str
        ``"given"`` (measured2base supplied) or ``"best-fit"`` (per model, rigid).
    """

    position_before: Array
    position_after: Array
    distance_before: Array
    distance_after: Array
    registration: str

    def stats(self) -> dict[str, ErrorStats]:
        return {
            "position_before": error_stats(self.position_before),
            "position_after": error_stats(self.position_after),
            "distance_before": error_stats(self.distance_before),
            "distance_after": error_stats(self.distance_after),
        }

    def as_block(self) -> dict:
        """Mapping for the JSON result (keys ending in ``_m`` are converted to mm there)."""
        return {
            "registration": self.registration,
            "per_pose_before_m": self.position_before,
            "per_pose_after_m": self.position_after,
            "distance_before_m": self.distance_before,
            "distance_after_m": self.distance_after,
            "stats": {k: v.as_mm_dict() for k, v in self.stats().items()},
        }


def _position_errors(
    robot: RobotModel, q: Array, measured: Array, measured2base: Array | None
) -> Array:
    model = tcp_positions(robot, q)
    if measured2base is None:
        return fit_rigid_transform(measured, model).residuals
    in_base = measured @ measured2base[:3, :3].T + measured2base[:3, 3]
    return np.linalg.norm(model - in_base, axis=1)


def validate(
    nominal: RobotModel,
    calibrated: RobotModel,
    q: ArrayLike,
    measured: ArrayLike,
    *,
    measured2base: ArrayLike | None = None,
    measured2base_before: ArrayLike | None = None,
    pairs: str = "consecutive",
) -> Validation:
    """Errors of ``nominal`` and ``calibrated`` at validation poses.

    Parameters
    ----------
    q : array_like, shape (n_poses, n_axes)
    measured : array_like, shape (n_poses, 3)
        Measured TCP points [m] in the measurement frame.
    measured2base : array_like, shape (4, 4), optional
        Measurement frame to base for the calibrated model (e.g. identified by the position
        model); when omitted each model is compared after its own best-fit rigid transform.
    measured2base_before : array_like, shape (4, 4), optional
        The same for the nominal model (default: ``measured2base``).
    """
    qa = calibrated.check_axes(q)
    pts = np.asarray(measured, dtype=float)
    if pts.shape != (qa.shape[0], 3) or not np.all(np.isfinite(pts)):
        raise DataError(
            f"validation: expected {qa.shape[0]} finite measured points, got shape {pts.shape}"
        )
    t_after = None if measured2base is None else check_transform(measured2base, "measured2base")
    t_before = t_after
    if measured2base_before is not None:
        t_before = check_transform(measured2base_before, "measured2base_before")
    before = _position_errors(nominal, qa, pts, t_before)
    after = _position_errors(calibrated, qa, pts, t_after)
    d_before = np.abs(distance_errors(tcp_positions(nominal, qa), pts, pairs))
    d_after = np.abs(distance_errors(tcp_positions(calibrated, qa), pts, pairs))
    return Validation(before, after, d_before, d_after, "best-fit" if t_after is None else "given")


def _rigid_basis(points: Array) -> Array:
    """Columns spanning small rigid motions of a point set, shape (3n, 6)."""
    n = points.shape[0]
    g = np.zeros((n, 3, 6))
    g[:, :, :3] = np.eye(3)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    # δp = ω × p  →  columns for ω_x, ω_y, ω_z
    g[:, 1, 3], g[:, 2, 3] = -z, y
    g[:, 0, 4], g[:, 2, 4] = z, -x
    g[:, 0, 5], g[:, 1, 5] = -y, x
    return g.reshape(3 * n, 6)


def predicted_rms_error(
    jacobian: ArrayLike, covariance: ArrayLike, points: ArrayLike, *, registered: bool = False
) -> float:
    """Expected RMS position error over a set of poses from a parameter covariance [m].

    Parameters
    ----------
    jacobian : array_like, shape (n_poses, 3, r) — ∂TCP/∂(identified parameters)
    covariance : array_like, shape (r, r) — of those parameters
    points : array_like, shape (n_poses, 3) — the TCP positions [m]
    registered : bool
        Expected error *after* the best-fit rigid transform (for models that cannot see the
        measurement frame): the rigid-motion part of the error field is projected out,
        ``E|P J δx|² = tr(P J C Jᵀ P)``.
    """
    jp = np.asarray(jacobian, dtype=float)
    n = jp.shape[0]
    j = jp.reshape(3 * n, -1)
    if registered:
        g = _rigid_basis(np.asarray(points, dtype=float))
        q, _ = np.linalg.qr(g)
        j = j - q @ (q.T @ j)
    total = np.einsum("ip,pq,iq->", j, np.asarray(covariance, dtype=float), j)
    return float(np.sqrt(max(total, 0.0) / n))
