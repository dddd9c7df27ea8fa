"""Residual models of identification (DESIGN.md section 4), each pure in the parameter vector
with an analytic Jacobian.

A model owns a :class:`ParameterLayout` made of the robot's kinematic quantities
(``j1.a`` …, ``base.*``, ``tool.*``) followed by the model's own quantities (the
measurement-frame placement ``rig.x … rig.rz``, wire anchors and offsets …), the nominal
vector ``x0`` and the measured data. ``residuals(x)`` is *measured − predicted* [m], and
``jacobian(x)`` is its derivative, shape (m, n_params). The common part,
:class:`ResidualModel`, is in ``_residual.py`` (re-exported here).

* :class:`PositionModel` — measured points (laser tracker, or located wire points) in the
  measurement frame, mapped into the base frame by ``rig2base`` (6 identified parameters)
  and compared with the TCP positions.
* :class:`DistanceModel` — the paper's eq. (4)–(5): distances between consecutive
  calibration points (or all pairs); invariant to the measurement frame, so no transform
  (in ``_distance_model.py``, re-exported here).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal.geometry import invert_transform, transform_from_pose, transform_points
from wirecal.identification._blocks import robot_columns_into
from wirecal.identification._distance_model import (
    DistanceModel,
    _check_covariance,
    distance_pairs,
)
from wirecal.identification._residual import (
    BASE_MODES,
    BASE_NAMES,
    DH_PATTERNS,
    FRAME_NAMES,
    TOOL_PATTERNS,
    Array,
    ResidualModel,
    _check_frame,
    _check_points,
    _check_q,
    _check_sigma,
    _floats,
    _frame_apply,
)
from wirecal.kinematics import (
    ParameterLayout,
    RobotModel,
    robot_layout,
    tcp_positions,
)

# The common part is re-exported: the other modules import it from here.
__all__ = [
    "BASE_MODES",
    "BASE_NAMES",
    "DH_PATTERNS",
    "FRAME_NAMES",
    "TOOL_PATTERNS",
    "DistanceModel",
    "PositionModel",
    "ResidualModel",
    "_check_q",
    "_check_sigma",
    "_floats",
    "distance_pairs",
]


@dataclass(frozen=True)
class PositionModel(ResidualModel):
    """Measured points vs TCP positions; ``rig2base`` (``rig.*``) identified.

    ``points`` are in the measurement frame (tracker frame, or the rig frame of located wire
    points) [m], shape (n_poses, 3). Residual rows are (pose, x/y/z) in the base frame:
    ``r = rig2base(p_meas) − FK(q)``.

    With ``point_covariance`` (n_poses, 3, 3) [m²], the covariance of each pose's residual
    in the base frame (located wire points: anisotropic; a tracker's mean of k readings:
    (σ² + ρ²/5)/k · I), the fit is generalised least squares: each pose's three residuals
    are whitened by the inverse Cholesky factor of its covariance scaled to the mean
    coordinate variance (so they stay in metres).
    """

    points: Array = field(default_factory=lambda: np.zeros((0, 3)))
    whiteners: Array | None = None  # (n_poses, 3, 3) inverse Cholesky of cov / mean var
    point_covariance: Array | None = None  # (n_poses, 3, 3) [m²], to rebuild without poses
    stated_sigma: float | None = None  # the sigma the user gave (None: derived)

    @classmethod
    def build(
        cls,
        robot: RobotModel,
        q: ArrayLike,
        points: ArrayLike,
        rig2base: ArrayLike | None = None,
        sigma: float | None = None,
        point_covariance: ArrayLike | None = None,
    ) -> PositionModel:
        qa = _check_q(robot, q)
        pts = _check_points(points, qa.shape[0], "position")
        frame0 = _check_frame(rig2base)
        sigma = stated_sigma = _check_sigma(sigma)
        whiteners = cov = None
        if point_covariance is not None:
            cov = _check_covariance(point_covariance, qa.shape[0], "position")
            mean_var = float(np.mean(np.trace(cov, axis1=1, axis2=2)) / 3.0)
            chol = np.linalg.cholesky(cov / mean_var)
            whiteners = np.linalg.inv(chol)
            # the whitened residuals have this standard deviation if the covariances hold
            sigma = float(np.sqrt(mean_var)) if sigma is None else sigma
        layout = robot_layout(robot) + ParameterLayout(FRAME_NAMES)
        x0 = np.concatenate([robot.parameter_vector(), frame0])
        rows = np.repeat(np.arange(qa.shape[0]), 3)
        return cls(
            robot=robot,
            layout=layout,
            x0=x0,
            q=qa,
            row_pose=rows,
            default_free=(*DH_PATTERNS, *TOOL_PATTERNS, "rig.*"),
            name="position",
            sigma=sigma,
            points=pts,
            frame_names=FRAME_NAMES,
            whiteners=whiteners,
            point_covariance=cov,
            stated_sigma=stated_sigma,
        )

    def without_poses(self, drop: ArrayLike) -> PositionModel:
        keep = ~np.asarray(drop, dtype=bool)
        cov = None if self.point_covariance is None else self.point_covariance[keep]
        sigma = self.sigma if cov is None else self.stated_sigma
        model = self._same_options(
            PositionModel.build(
                self.robot,
                self.q[keep],
                self.points[keep],
                self.x0[self.n_robot :],
                sigma,
                point_covariance=cov,
            )
        )
        return model.with_covariates(self.kept_covariates(keep))

    def raw_residuals(self, x: ArrayLike) -> Array:
        xv = np.asarray(x, dtype=float)
        meas, _ = _frame_apply(xv[self.n_robot :], self.points, jacobian=False)
        return (meas - self._tcp(self.robot_part(xv))).ravel()

    def residuals(self, x: ArrayLike) -> Array:
        r = self.raw_residuals(x)
        if self.whiteners is None:
            return r
        return np.einsum("nij,nj->ni", self.whiteners, r.reshape(-1, 3)).ravel()

    def jacobian(self, x: ArrayLike) -> Array:
        return self._jacobian(np.asarray(x, dtype=float), self.points)

    def jacobian_columns(self, x: ArrayLike, cols: NDArray[np.intp]) -> Array:
        return self._jacobian(np.asarray(x, dtype=float), self.points, np.asarray(cols))

    def _jacobian(self, xv: Array, points: Array, cols: NDArray[np.intp] | None = None) -> Array:
        n = self.n_robot
        cols = np.arange(len(self.layout)) if cols is None else cols
        out = np.empty((self.n_poses, 3, cols.size))
        robot = np.flatnonzero(cols < n)
        robot_columns_into(
            out, self.robot, self.q, self.robot_part(xv), cols[robot], robot, -1.0,
            dict(self.covariates),
        )  # fmt: skip
        frame = np.flatnonzero(cols >= n)
        if frame.size:
            _, jf = _frame_apply(xv[n:], points)
            out[:, :, frame] = jf[:, :, cols[frame] - n]
        if self.whiteners is not None:
            out = np.einsum("nij,njp->nip", self.whiteners, out)
        return out.reshape(3 * self.n_poses, cols.size)

    def structural_jacobian(self, x: ArrayLike) -> Array:
        xv = np.asarray(x, dtype=float)
        frame = transform_from_pose(xv[self.n_robot :])
        predicted = tcp_positions(
            self.robot, self.q, self.robot_part(xv), covariates=self.covariates
        )
        in_rig = transform_points(invert_transform(frame), predicted)
        return self._jacobian(xv, in_rig)
