"""Residual models of identification (DESIGN.md section 4), each pure in the parameter vector
with an analytic Jacobian.

A model owns a :class:`ParameterLayout` made of the robot's kinematic quantities
(``j1.a`` …, ``base.*``, ``tool.*``) followed by the model's own quantities (the
measurement-frame placement ``rig.x … rig.rz``, wire anchors and offsets …), the nominal
vector ``x0`` and the measured data. ``residuals(x)`` is *measured − predicted* [m], and
``jacobian(x)`` is its derivative, shape (m, n_params).

* :class:`PositionModel` — measured points (laser tracker, or located wire points) in the
  measurement frame, mapped into the base frame by ``rig2base`` (6 identified parameters)
  and compared with the TCP positions.
* :class:`DistanceModel` — the paper's eq. (4)–(5): distances between consecutive
  calibration points (or all pairs); invariant to the measurement frame, so no transform.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from dataclasses import replace as replace_model

import numpy as np
import scipy.linalg
import scipy.sparse
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import matrix_from_euler_zyx, rot_y, rot_z, transform_from_pose
from wirecal.identification._blocks import robot_columns_into
from wirecal.kinematics import (
    ParameterLayout,
    RobotModel,
    parameter_jacobian,
    robot_layout,
    tcp_positions,
)

Array = NDArray[np.float64]

#: The plain DH quantities of every joint (freed by default with the tool and the frame).
DH_PATTERNS = ("j*.a", "j*.d", "j*.alpha", "j*.theta")
#: The tool centre point in the flange frame: free by default in every model (each sees
#: the TCP, or its displacements), reported as the tool rather than absorbed into j6.d.
TOOL_PATTERNS = ("tool.*",)
FRAME_NAMES = ("rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz")
BASE_NAMES = ("base.x", "base.y", "base.z", "base.rx", "base.ry", "base.rz")
#: ``base`` choices of :func:`wirecal.identification.build_model`.
BASE_MODES = ("nominal", "measured")


def _floats(value: ArrayLike, what: str) -> Array:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{what}: expected numbers, got {type(value).__name__}") from None


def _check_q(robot: RobotModel, q: ArrayLike) -> Array:
    if not isinstance(robot, RobotModel):
        raise DataError(f"robot: expected a RobotModel, got {type(robot).__name__}")
    arr = robot.check_axes(_floats(q, "axis values"))
    if not np.all(np.isfinite(arr)):
        raise DataError("axis values must be finite numbers")
    return arr


def _check_points(points: ArrayLike, n_poses: int, kind: str) -> Array:
    pts = _floats(points, f"{kind} model: measured points")
    if pts.shape != (n_poses, 3) or not np.all(np.isfinite(pts)):
        raise DataError(
            f"{kind} model: expected {n_poses} finite measured points (n, 3), got shape {pts.shape}"
        )
    return pts


def _check_sigma(sigma: float | None) -> float | None:
    if sigma is not None and (
        isinstance(sigma, bool) or not isinstance(sigma, int | float | np.integer | np.floating)
    ):
        raise DataError(f"sigma (stated measurement noise) must be a number > 0 m, got {sigma!r}")
    if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
        raise DataError(f"sigma (stated measurement noise) must be > 0 m, got {sigma}")
    return sigma


def _check_frame(frame: ArrayLike | None, what: str = "rig2base") -> Array:
    if frame is None:
        return np.zeros(6)
    f = np.asarray(frame, dtype=float)
    if f.shape != (6,) or not np.all(np.isfinite(f)):
        raise DataError(
            f"{what}: expected 6 finite values [x, y, z, rx, ry, rz] [m, rad], got {f.tolist()}"
        )
    return f


@dataclass(frozen=True)
class ResidualModel:
    """Common part of every residual model (subclasses fill ``residuals``/``jacobian``).

    Attributes
    ----------
    robot : RobotModel
        The nominal robot (its parameter vector is the start of ``x0``).
    layout : ParameterLayout
        Robot quantities followed by the model's own.
    x0 : ndarray, shape (n_params,)
        Nominal values [m, rad].
    q : ndarray, shape (n_poses, n_axes)
        Axis values of the calibration poses [rad or m].
    row_pose : ndarray of int, shape (m,)
        The pose each residual row belongs to (for per-pose statistics and outliers).
    default_free : tuple of str
        Glob patterns freed when the user gives no ``free`` list.
    """

    robot: RobotModel
    layout: ParameterLayout
    x0: Array
    q: Array
    row_pose: NDArray[np.intp]
    default_free: tuple[str, ...]
    name: str = "model"
    sigma: float | None = None  # stated noise per residual [m], for the chi-square test
    default_fix: tuple[str, ...] = ()  # patterns fixed when the user gives no free list
    extra: dict = field(default_factory=dict, compare=False)
    #: ``"nominal"``: the robot keeps its base, the measurement frame absorbs what trades
    #: with it; ``"measured"``: the frame stays as given and the robot's ``base.*`` is free.
    base: str = "nominal"
    #: Names of the instrument parameters that place the measurement frame (``rig.*``, a
    #: single wire's anchor): replaced by ``base.*`` when the base is measured.
    frame_names: tuple[str, ...] = ()

    def with_base(self, base: str) -> ResidualModel:
        """The model with the base ``"nominal"`` (frame free) or ``"measured"`` (the frame
        fixed as given, the robot's base free in its place)."""
        if base not in BASE_MODES:
            raise DataError(f"base must be one of {', '.join(BASE_MODES)}, got {base!r}")
        if base == self.base:
            return self
        if not self.frame_names:
            raise DataError(
                f"{self.name} model: a measured base needs a model that sees the measurement "
                "frame (distances do not depend on it)"
            )
        if self.base != "nominal":
            raise DataError(f"{self.name} model: build it again for a nominal base")
        # fixing the frame overrides the default free patterns (free_mask applies the fix last)
        lengths_only = all(n.rsplit(".", 1)[-1] in ("x", "y", "z") for n in self.frame_names)
        free = (*self.default_free, *(BASE_NAMES[:3] if lengths_only else BASE_NAMES))
        fix = (*self.default_fix, *(n for n in self.frame_names if n not in self.default_fix))
        return replace_model(self, default_free=free, default_fix=fix, base=base)

    def _same_options(self, other: ResidualModel) -> ResidualModel:
        """``other`` (this model rebuilt on fewer poses) with this model's free-set options."""
        return replace_model(
            other, default_free=self.default_free, default_fix=self.default_fix, base=self.base
        )

    @property
    def n_robot(self) -> int:
        return len(robot_layout(self.robot))

    @property
    def n_residuals(self) -> int:
        return int(self.row_pose.shape[0])

    @property
    def n_poses(self) -> int:
        return int(self.q.shape[0])

    def robot_part(self, x: ArrayLike) -> Array:
        return np.asarray(x, dtype=float)[: self.n_robot]

    def robot_at(self, x: ArrayLike) -> RobotModel:
        """The robot with the kinematic quantities of ``x``."""
        return self.robot.with_parameter_vector(self.robot_part(x))

    def residuals(self, x: ArrayLike) -> Array:  # pragma: no cover - abstract
        raise NotImplementedError

    def jacobian(self, x: ArrayLike) -> Array:  # pragma: no cover - abstract
        raise NotImplementedError

    def row_poses(self) -> NDArray[np.intp]:
        """The poses each residual row depends on, shape (m, k) (k = 2 for distances)."""
        return self.row_pose[:, None]

    def raw_residuals(self, x: ArrayLike) -> Array:
        """Residuals before any whitening, row by row as in :meth:`residuals` (for outlier
        flags: a whitened row mixes several measurements)."""
        return self.residuals(x)

    def without_poses(self, drop: ArrayLike) -> ResidualModel:  # pragma: no cover - abstract
        """The same model built without the poses where ``drop`` is true."""
        raise NotImplementedError

    def noise_map(self, x: ArrayLike):
        """``None``: the residuals are independent measurement errors. A model whose
        residuals share errors returns the (sparse) map D with ``r ≈ D ε``, ε iid; the
        covariance is then the sandwich form (see :func:`wirecal.identification.calibrate`)."""
        return None

    def tcp_jacobian(self, x: ArrayLike, q: ArrayLike) -> Array:
        """∂(TCP relative to the measurement frame)/∂x at axis values ``q``, expressed in
        the base frame, shape (n, 3, n_params) [m per m, rad or 1].

        The robot's columns move the TCP; the frame's move the instrument the other way
        (a frame shift ``rig.z`` looks like ``−j1.d``). This is what a TCP error means when
        the frame and the robot's base trade: the error the instrument would see.
        """
        xv = np.asarray(x, dtype=float)
        qa = _check_q(self.robot, q)
        n = self.n_robot
        out = np.zeros((qa.shape[0], 3, len(self.layout)))
        out[:, :, :n] = parameter_jacobian(self.robot, qa, self.robot_part(xv))
        if all(f in self.layout for f in FRAME_NAMES):
            idx = [self.layout.index(f) for f in FRAME_NAMES]
            frame = xv[idx]
            tcp = tcp_positions(self.robot, qa, self.robot_part(xv))
            t = transform_from_pose(frame)
            in_rig = (tcp - t[:3, 3]) @ t[:3, :3]
            _, jf = _frame_apply(frame, in_rig)
            out[:, :, idx] = -jf
            anchors = [nm for nm in self.frame_names if nm not in FRAME_NAMES]
            for nm in anchors:  # a single wire's anchor, in the rig frame
                axis = "xyz".index(nm.rsplit(".", 1)[-1])
                out[:, :, self.layout.index(nm)] = -t[:3, axis]
        return out

    def frame_motion(self, x: ArrayLike) -> Array:
        """4×4 motion M taking the base frame of the robot at ``x`` to the base frame the
        given (nominal) frame and instrument define: ``M = T(x0) · T(x)⁻¹`` for a placement
        ``rig.*``, the shift ``p_o(x0) − p_o(x)`` of a single wire's anchor; the identity for
        models that see no frame.

        The frame carries what trades with the robot's base (``rig.z`` for ``j1.d``), so
        ``M · FK(q)`` is the calibrated TCP where the instrument, placed as given, sees it.
        """
        xv = np.asarray(x, dtype=float)
        out = np.eye(4)
        if not self.frame_names or not all(f in self.layout for f in FRAME_NAMES):
            return out
        idx = [self.layout.index(f) for f in FRAME_NAMES]
        t_id, t_nom = transform_from_pose(xv[idx]), transform_from_pose(self.x0[idx])
        out = t_nom @ np.linalg.inv(t_id)
        anchors = [n for n in self.frame_names if n not in FRAME_NAMES]
        if anchors:
            a_idx = [self.layout.index(n) for n in anchors]
            shift = t_nom[:3, :3] @ (self.x0[a_idx] - xv[a_idx])
            out[:3, 3] += shift
        return out

    def jacobian_columns(self, x: ArrayLike, cols: NDArray[np.intp]) -> Array:
        """``jacobian(x)[:, cols]`` (models skip the robot's part when no column needs it)."""
        return self.jacobian(x)[:, cols]

    def structural_jacobian(self, x: ArrayLike) -> Array:
        """The Jacobian with the measurements replaced by the model's own predictions.

        Identifiability is a property of the model and the poses, not of the measured
        values: where the data enter the Jacobian (the frame columns of the position
        model), the nominal error of the robot would otherwise make exactly dependent
        columns look independent.
        """
        return self.jacobian(x)


def _frame_apply(pose6: Array, points: Array, jacobian: bool = True) -> tuple[Array, Array]:
    """``rig2base`` applied to points in the rig frame, and its (n, 3, 6) Jacobian (an
    empty array with ``jacobian=False``)."""
    r = matrix_from_euler_zyx(pose6[3], pose6[4], pose6[5])
    rotated = points @ r.T
    out = rotated + pose6[:3]
    if not jacobian:
        return out, np.zeros((0, 3, 6))
    jac = np.zeros((points.shape[0], 3, 6))
    jac[:, :, :3] = np.eye(3)
    rz = rot_z(pose6[5])
    axes = (
        rz @ rot_y(pose6[4]) @ np.array([1.0, 0, 0]),
        rz @ np.array([0, 1.0, 0]),
        np.array([0, 0, 1.0]),
    )
    for k, axis in enumerate(axes):  # axis × p for every p, as one product with [axis]×
        jac[:, :, 3 + k] = rotated @ np.cross(axis, np.eye(3))
    return out, jac


@dataclass(frozen=True)
class PositionModel(ResidualModel):
    """Measured points vs TCP positions; ``rig2base`` (``rig.*``) identified.

    ``points`` are in the measurement frame (tracker frame, or the rig frame of located wire
    points) [m], shape (n_poses, 3). Residual rows are (pose, x/y/z) in the base frame:
    ``r = rig2base(p_meas) − FK(q)``.
    """

    points: Array = field(default_factory=lambda: np.zeros((0, 3)))

    @classmethod
    def build(
        cls,
        robot: RobotModel,
        q: ArrayLike,
        points: ArrayLike,
        rig2base: ArrayLike | None = None,
        sigma: float | None = None,
    ) -> PositionModel:
        qa = _check_q(robot, q)
        pts = _check_points(points, qa.shape[0], "position")
        frame0 = _check_frame(rig2base)
        sigma = _check_sigma(sigma)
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
        )

    def without_poses(self, drop: ArrayLike) -> PositionModel:
        keep = ~np.asarray(drop, dtype=bool)
        return self._same_options(
            PositionModel.build(
                self.robot, self.q[keep], self.points[keep], self.x0[self.n_robot :], self.sigma
            )
        )

    def residuals(self, x: ArrayLike) -> Array:
        xv = np.asarray(x, dtype=float)
        meas, _ = _frame_apply(xv[self.n_robot :], self.points, jacobian=False)
        return (meas - self._tcp(self.robot_part(xv))).ravel()

    def _tcp(self, robot_x: Array) -> Array:
        """TCP positions at ``robot_x``, remembered for the last vector asked: a fit of the
        frame alone (the "before" registration) moves no joint, and would otherwise run
        FK over every pose at each of its evaluations."""
        key = robot_x.tobytes()
        memo = self.__dict__.get("_tcp_memo")
        if memo is not None and memo[0] == key:
            return memo[1]
        tcp = tcp_positions(self.robot, self.q, robot_x)
        tcp.flags.writeable = False
        object.__setattr__(self, "_tcp_memo", (key, tcp))
        return tcp

    def jacobian(self, x: ArrayLike) -> Array:
        return self._jacobian(np.asarray(x, dtype=float), self.points)

    def jacobian_columns(self, x: ArrayLike, cols: NDArray[np.intp]) -> Array:
        return self._jacobian(np.asarray(x, dtype=float), self.points, np.asarray(cols))

    def _jacobian(self, xv: Array, points: Array, cols: NDArray[np.intp] | None = None) -> Array:
        n = self.n_robot
        cols = np.arange(len(self.layout)) if cols is None else cols
        out = np.empty((self.n_poses, 3, cols.size))
        robot = np.flatnonzero(cols < n)
        robot_columns_into(out, self.robot, self.q, self.robot_part(xv), cols[robot], robot, -1.0)
        frame = np.flatnonzero(cols >= n)
        if frame.size:
            _, jf = _frame_apply(xv[n:], points)
            out[:, :, frame] = jf[:, :, cols[frame] - n]
        return out.reshape(3 * self.n_poses, cols.size)

    def structural_jacobian(self, x: ArrayLike) -> Array:
        xv = np.asarray(x, dtype=float)
        frame = transform_from_pose(xv[self.n_robot :])
        predicted = tcp_positions(self.robot, self.q, self.robot_part(xv))
        in_rig = (predicted - frame[:3, 3]) @ frame[:3, :3]
        return self._jacobian(xv, in_rig)


def distance_pairs(n_poses: int, kind: str) -> NDArray[np.intp]:
    """Index pairs (i, j): ``consecutive`` (i, i+1) as eq. (5), or ``all`` i < j."""
    if kind == "consecutive":
        i = np.arange(n_poses - 1)
        return np.stack([i, i + 1], axis=1)
    if kind == "all":
        i, j = np.triu_indices(n_poses, k=1)
        return np.stack([i, j], axis=1)
    raise DataError(f"distance pairs must be 'consecutive' or 'all', got {kind!r}")


@dataclass(frozen=True)
class DistanceModel(ResidualModel):
    """Paper eq. (4)–(5): ``L_m − L`` over pairs of calibration points.

    ``L_m = |P_m^j − P_m^i|`` from the measured points (any frame), ``L = |P^j − P^i|`` from
    the model; no frame transform is involved, so none is identified.

    With ``point_covariance`` (consecutive pairs only) the fit is generalised least squares:
    located wire points have very different, anisotropic errors from pose to pose, and
    consecutive distances share a point, so ``Cov(L_i, L_{i+1}) = −u_iᵀ C_{i+1} u_{i+1}``.
    The residuals are whitened by the banded Cholesky factor of that tridiagonal covariance
    (scaled to its mean variance, so they stay in metres); without it the paper's unweighted
    sum of squares, whose covariance estimate is then only approximate.
    """

    points: Array = field(default_factory=lambda: np.zeros((0, 3)))
    pairs: NDArray[np.intp] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.intp))
    measured: Array = field(default_factory=lambda: np.zeros(0))
    chol_banded: Array | None = None  # lower Cholesky factor of Cov(L)/mean var, banded (2, m)
    point_covariance: Array | None = None  # (n_poses, 3, 3) [m²], for the GLS weights
    stated_sigma: float | None = None  # the sigma the user gave (None: derived)

    @classmethod
    def build(
        cls,
        robot: RobotModel,
        q: ArrayLike,
        points: ArrayLike,
        pairs: str = "consecutive",
        sigma: float | None = None,
        point_covariance: ArrayLike | None = None,
    ) -> DistanceModel:
        qa = _check_q(robot, q)
        pts = _check_points(points, qa.shape[0], "distance")
        if qa.shape[0] < 2:
            raise DataError("distance model: needs at least 2 poses")
        sigma = stated_sigma = _check_sigma(sigma)
        pr = distance_pairs(qa.shape[0], pairs)
        measured = np.linalg.norm(pts[pr[:, 1]] - pts[pr[:, 0]], axis=1)
        if np.any(measured < 1e-9):
            k = int(np.flatnonzero(measured < 1e-9)[0])
            raise DataError(
                f"distance model: poses {pr[k, 0] + 1} and {pr[k, 1] + 1} are at the same point"
            )
        chol = None
        if point_covariance is not None:
            if pairs != "consecutive":
                raise DataError(
                    "distance model: point covariances need consecutive pairs (all pairs are "
                    "linearly dependent: their covariance is singular)"
                )
            cov = np.asarray(point_covariance, dtype=float)
            if cov.shape != (qa.shape[0], 3, 3) or not np.all(np.isfinite(cov)):
                raise DataError(
                    f"distance model: point_covariance must have shape ({qa.shape[0]}, 3, 3)"
                )
            eig = np.linalg.eigvalsh(0.5 * (cov + np.swapaxes(cov, 1, 2)))
            if np.any(eig[:, 0] <= 0):
                k = int(np.flatnonzero(eig[:, 0] <= 0)[0])
                raise DataError(
                    f"distance model: point_covariance of pose {k + 1} is not positive definite"
                )
            chol, mean_var = _distance_cholesky(pts, pr, cov)
            # the whitened residuals have this standard deviation if the covariances hold
            sigma = float(np.sqrt(mean_var)) if sigma is None else sigma
        return cls(
            robot=robot,
            layout=robot_layout(robot),
            x0=robot.parameter_vector(),
            q=qa,
            row_pose=pr[:, 1].copy(),
            default_free=(*DH_PATTERNS, *TOOL_PATTERNS),
            name="distance" if pairs == "consecutive" else "distance-all",
            sigma=sigma,
            points=pts,
            pairs=pr,
            measured=measured,
            chol_banded=chol,
            point_covariance=None if point_covariance is None else cov,
            stated_sigma=stated_sigma,
        )

    def row_poses(self) -> NDArray[np.intp]:
        return self.pairs

    def raw_residuals(self, x: ArrayLike) -> Array:
        return self.measured - self._predicted(x)[1]

    def without_poses(self, drop: ArrayLike) -> DistanceModel:
        keep = ~np.asarray(drop, dtype=bool)
        cov = None if self.point_covariance is None else self.point_covariance[keep]
        return self._same_options(
            DistanceModel.build(
                self.robot,
                self.q[keep],
                self.points[keep],
                "consecutive" if self.name == "distance" else "all",
                sigma=self.stated_sigma,
                point_covariance=cov,
            )
        )

    def _whiten(self, a: Array) -> Array:
        if self.chol_banded is None:
            return a
        return scipy.linalg.solve_banded((1, 0), self.chol_banded, a)

    def _predicted(self, x: ArrayLike) -> tuple[Array, Array]:
        p = tcp_positions(self.robot, self.q, self.robot_part(x))
        diff = p[self.pairs[:, 1]] - p[self.pairs[:, 0]]
        return diff, np.linalg.norm(diff, axis=1)

    def residuals(self, x: ArrayLike) -> Array:
        return self._whiten(self.measured - self._predicted(x)[1])

    def jacobian(self, x: ArrayLike) -> Array:
        diff, length = self._predicted(x)
        jp = parameter_jacobian(self.robot, self.q, self.robot_part(x))
        # d|Pj − Pi| = uᵀ (Jj − Ji) = D · vec(J) with the sparse pair map D; the residual is
        # measured − model, hence the sign. D avoids copying J once per pair (all pairs).
        d = _pair_map(self.pairs, diff / length[:, None], self.n_poses)
        return -self._whiten(d @ jp.reshape(3 * self.n_poses, -1))

    def noise_map(self, x: ArrayLike) -> scipy.sparse.csr_array | None:
        """How point noise reaches the residuals: ``r ≈ D ε`` with ε the measured points'
        coordinate errors (iid, m × 3n sparse). ``None`` when the residuals are whitened
        (they are then independent by construction)."""
        if self.chol_banded is not None:
            return None
        diff, length = self._predicted(x)
        return _pair_map(self.pairs, diff / length[:, None], self.n_poses)


def _pair_map(pairs: NDArray[np.intp], u: Array, n_poses: int) -> scipy.sparse.csr_array:
    """Sparse (n_pairs, 3 n_poses) map of point displacements to pair distances:
    row k holds +u_k at point j and −u_k at point i of pair k = (i, j)."""
    m = pairs.shape[0]
    rows = np.repeat(np.arange(m), 6)
    cols = np.concatenate(
        [3 * pairs[:, 1:2] + np.arange(3), 3 * pairs[:, 0:1] + np.arange(3)], axis=1
    ).ravel()
    vals = np.concatenate([u, -u], axis=1).ravel()
    return scipy.sparse.csr_array((vals, (rows, cols)), shape=(m, 3 * n_poses))


def _distance_cholesky(points: Array, pairs: NDArray[np.intp], cov: Array) -> tuple[Array, float]:
    """Banded lower Cholesky factor of Cov(L) / mean(Var L) for consecutive pairs, and
    mean(Var L) [m²]."""
    d = points[pairs[:, 1]] - points[pairs[:, 0]]
    u = d / np.linalg.norm(d, axis=1)[:, None]
    a, b = pairs[:, 0], pairs[:, 1]
    var = np.einsum("mi,mij,mj->m", u, cov[a] + cov[b], u)
    off = -np.einsum("mi,mij,mj->m", u[:-1], cov[b[:-1]], u[1:])  # Cov(L_i, L_{i+1})
    scale = float(np.mean(var))
    banded = np.zeros((2, var.size))
    banded[0] = var / scale
    banded[1, :-1] = off / scale
    try:
        return scipy.linalg.cholesky_banded(banded, lower=True), scale
    except np.linalg.LinAlgError:
        raise DataError(
            "distance model: the distance covariance is not positive definite"
        ) from None
