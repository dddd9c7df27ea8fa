"""The common part of every residual model (:class:`ResidualModel`): the parameter layout of
the robot followed by the model's own quantities, the free-set defaults, the measured base
option, the TCP Jacobian relative to the measurement frame, and the checks of the arrays the
models are built from. The models themselves are in ``_models.py`` (points and distances)
and ``_wire_models.py`` (raw wire readings).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from dataclasses import replace as replace_model
from functools import cached_property
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import (
    check_points,
    invert_transform,
    matrix_from_euler_zyx,
    rot_y,
    rot_z,
    transform_from_pose,
    transform_points,
)
from wirecal.kinematics import (
    ParameterLayout,
    RobotModel,
    check_covariates,
    parameter_jacobian,
    robot_layout,
    tcp_positions,
)

Array = NDArray[np.float64]
_M = TypeVar("_M", bound="ResidualModel")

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
    """One measured point per pose (geometry's point checker, the pose count on top)."""
    what = f"{kind} model: expected {n_poses} finite measured points (n, 3)"
    try:
        pts = check_points(points, what, min_points=0)
    except DataError as exc:
        raise DataError(f"{exc}") from None
    if pts.shape[0] != n_poses:
        raise DataError(f"{what}, got shape {pts.shape}")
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
        Glob patterns freed when the user gives no ``free`` list (the robot's joint-term
        parameters are added to them).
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
    #: Per-pose covariates of the joint terms (``payload`` [kg], ``temperature`` [K],
    #: ``time`` [s]; :func:`wirecal.kinematics.check_covariates`), passed to FK.
    covariates: Mapping[str, Array] = field(default_factory=dict, compare=False)

    def with_covariates(self: _M, covariates: object) -> _M:
        """The model with per-pose covariates (checked: one value per pose, SI)."""
        if not covariates and not self.covariates:
            return self
        return replace_model(self, covariates=check_covariates(covariates, self.n_poses))

    def kept_covariates(self, keep: ArrayLike) -> dict[str, Array]:
        """The covariates of the poses where ``keep`` is true (for ``without_poses``)."""
        k = np.asarray(keep, dtype=bool)
        return {name: v[k] for name, v in self.covariates.items()}

    def __post_init__(self) -> None:
        # A joint error term enabled on the robot (``j2.scale``) is there to be estimated:
        # free by default in every model, like the geometric parameters.
        if self.robot.convention == "urdf" and any(p in DH_PATTERNS for p in self.default_free):
            # a URDF joint's quantities are its origin and offset (j1.x … j1.yaw, j1.theta)
            terms = set(self.robot.term_names)
            joint_names = tuple(
                n for n in robot_layout(self.robot).names if n[0] == "j" and n not in terms
            )
            free = tuple(p for p in self.default_free if p not in DH_PATTERNS)
            object.__setattr__(self, "default_free", (*joint_names, *free))
        missing = tuple(n for n in self.robot.term_names if n not in self.default_free)
        if missing:
            object.__setattr__(self, "default_free", (*self.default_free, *missing))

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

    def _same_options(self, other: _M) -> _M:
        """``other`` (this model rebuilt on fewer poses) with this model's free-set options."""
        return replace_model(
            other, default_free=self.default_free, default_fix=self.default_fix, base=self.base
        )

    @cached_property
    def n_robot(self) -> int:
        """The robot's parameter count (computed once: every evaluation slices by it)."""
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

    def _tcp(self, robot_x: Array) -> Array:
        """TCP positions at ``robot_x``, remembered for the last vector asked (read-only):
        the Jacobian follows the residuals at the same point, and a fit of the frame or the
        instrument alone (the "before" registration) moves no joint, and would otherwise
        run FK over every pose at each of its evaluations."""
        key = robot_x.tobytes()
        memo = self.__dict__.get("_tcp_memo")
        if memo is not None and memo[0] == key:
            return memo[1]
        tcp = tcp_positions(self.robot, self.q, robot_x, covariates=self.covariates)
        tcp.flags.writeable = False
        object.__setattr__(self, "_tcp_memo", (key, tcp))
        return tcp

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
        cov = self.covariates if q is self.q else None  # other poses: covariates not known
        out[:, :, :n] = parameter_jacobian(self.robot, qa, self.robot_part(xv), covariates=cov)
        if all(f in self.layout for f in FRAME_NAMES):
            idx = [self.layout.index(f) for f in FRAME_NAMES]
            frame = xv[idx]
            tcp = tcp_positions(self.robot, qa, self.robot_part(xv), covariates=cov)
            t = transform_from_pose(frame)
            in_rig = transform_points(invert_transform(t), tcp)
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
