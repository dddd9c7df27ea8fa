"""Residual models on raw readings of any measurement system
(:class:`wirecal.measurement.MeasurementSystem`).

* :class:`WireModel` (beyond the paper) — every reading against the system's model applied
  to the TCP, ``reading = system.readings(FK(q))``, the robot's and the system's own
  parameters identified together (Jacobians from ``system.jacobians``). For a wire rig:
  ``l = offset + scale·(r φ + √(D² − r²))`` at ``p_rig = rig2base⁻¹ · FK(q)``, with the
  placement ``rig.x … rig.rz``, the per-wire offsets and, on request, scales, anchors, axes
  and radii; for a ball-bar ``offset + scale·|FK(q) − P_o|`` with the pivot ``bar.pivot.*``
  and ``bar.offset``; for a point system (tracker) its coordinates, which makes it the
  ``position`` model. Missing readings (NaN: a routing of the multiplexed system not taken
  at that pose) drop out row by row. No error propagates through a locate step, which
  makes it the statistically best use of the data.
* :func:`point_distance_model` — the paper's eq. (6)–(7) for a one-reading system (the
  single-wire system S2, or a ball-bar): its readings against its model from the reference
  point P_o to the TCP; P_o (the wire's ``anchor``, the bar's ``pivot``) and the zero offset
  are identified with the robot errors.

Parameter names of a wire ``w1``: ``w1.anchor.x|y|z``, ``w1.offset``, ``w1.scale``,
``w1.axis.az|el``, ``w1.radius`` (rig frame, SI).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._models import (
    DH_PATTERNS,
    TOOL_PATTERNS,
    ResidualModel,
    _check_q,
    _check_sigma,
    _floats,
)
from wirecal.kinematics import ParameterLayout, parameter_jacobian, robot_layout, tcp_positions
from wirecal.measurement import (
    MeasurementSystem,
    WireRig,
    reading_label,
    rig_jacobians,
)

Array = NDArray[np.float64]

#: The largest whole Jacobian (elements) a model keeps for the next request at its point.
_JAC_MEMO_MAX = 1 << 18


@dataclass(frozen=True)
class WireModel(ResidualModel):
    """Raw readings of a measurement system vs its model at the TCP (module docstring).

    The instrument part of the parameter vector is ``rig.parameter_names`` (for a wire rig
    ``rig.x …``, then every wire's fields; for a ball-bar ``bar.pivot.x …``), evaluated
    through the system's ``jacobians``. ``rig`` is any
    :class:`~wirecal.measurement.MeasurementSystem`; its ``default_free`` patterns are freed
    with the robot's, its ``frame_names`` are what a measured base fixes.

    Weighting (optional, generalised least squares): with ``reading_sigma`` (per wire) and
    ``point_variance`` (the variance per axis of the robot's TCP displacement at a visit,
    e.g. ρ²/5 for a uniform repeatability ball of radius ρ) the readings of one pose are
    correlated: wires read on the same visit (the same ``rig.occasions`` value) see the same
    displacement, ``Σ_ij = σ_i² δ_ij + v g_i·g_j`` with ``g`` the wire directions at the TCP.
    Each pose's residuals are then whitened by the inverse Cholesky factor of its Σ (scaled
    to the mean reading variance, so they stay in metres).
    """

    rig: MeasurementSystem | None = None
    readings: Array = field(default_factory=lambda: np.zeros((0, 0)))
    valid: NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))
    whiteners: Array | None = None  # (n_poses, k, k), zero rows/columns for missing readings
    # how the model was built, to rebuild it without some poses
    build_options: dict = field(default_factory=dict, compare=False)

    @classmethod
    def build(
        cls,
        robot,
        q: ArrayLike,
        readings: ArrayLike,
        rig: MeasurementSystem,
        *,
        sigma: float | None = None,
        default_free: Sequence[str] | None = None,
        default_fix: Sequence[str] = (),
        name: str = "wire",
        reading_sigma: float | ArrayLike | None = None,
        point_variance: float = 0.0,
        frame_names: Sequence[str] | None = None,
        counts: ArrayLike | None = None,
    ) -> WireModel:
        _check_rig(rig, name)
        if frame_names is None:
            frame_names = rig.frame_names
        qa = _check_q(robot, q)
        rd = _floats(readings, f"{name} model: readings")
        if np.any(np.isinf(rd)):
            raise DataError(f"{name} model: readings must be finite (NaN marks a missing one)")
        if rd.shape != (qa.shape[0], rig.n_readings):
            raise DataError(
                f"{name} model: expected readings with shape ({qa.shape[0]}, {rig.n_readings}) "
                f"(poses × readings of {rig.kind} {rig.name!r}), got {rd.shape}"
            )
        sigma = stated_sigma = _check_sigma(sigma)
        valid = np.isfinite(rd)
        if not valid.any():
            raise DataError(f"{name} model: no readings")
        whiteners = None
        if reading_sigma is not None:
            whiteners, mean_var = _pose_whiteners(
                robot, qa, rig, valid, reading_sigma, point_variance, counts
            )
            # the whitened residuals have this standard deviation if the noise model holds
            sigma = float(np.sqrt(mean_var)) if sigma is None else sigma
        layout = robot_layout(robot) + ParameterLayout(rig.parameter_names)
        x0 = np.concatenate([robot.parameter_vector(), rig.parameter_values()])
        pose_idx, _ = np.nonzero(valid)
        free = (
            tuple(default_free)
            if default_free is not None
            else (*DH_PATTERNS, *TOOL_PATTERNS, *rig.default_free)
        )
        return cls(
            robot=robot,
            layout=layout,
            x0=x0,
            q=qa,
            row_pose=pose_idx,
            default_free=free,
            default_fix=tuple(default_fix),
            name=name,
            sigma=sigma,
            rig=rig,
            readings=rd,
            valid=valid,
            whiteners=whiteners,
            frame_names=tuple(frame_names),
            build_options={
                "sigma": stated_sigma,
                "default_free": default_free,
                "default_fix": tuple(default_fix),
                "name": name,
                "reading_sigma": reading_sigma,
                "point_variance": point_variance,
                "frame_names": tuple(frame_names),
                "counts": None if counts is None else np.asarray(counts),
            },
        )

    @property
    def quantity(self) -> str:
        """What a residual is, named after the system's reading (``wire reading residual``,
        ``ball-bar reading residual``)."""
        return f"{reading_label(self.rig)} residual"

    def rig_at(self, x: ArrayLike) -> MeasurementSystem:
        """The measurement system with the instrument parameters of ``x`` (the last one
        asked is remembered: a fit evaluates the residuals and the Jacobian at each point)."""
        if self.rig is None:
            raise DataError(f"{self.name} model: built without a measurement system")
        part = np.array(np.asarray(x, dtype=float)[self.n_robot :])
        key = part.tobytes()
        memo = self.__dict__.get("_rig_memo")
        if memo is not None and memo[0] == key:
            return memo[1]
        rig = self.rig.with_parameters(part)
        object.__setattr__(self, "_rig_memo", (key, rig))
        return rig

    def predicted(self, x: ArrayLike) -> Array:
        """Predicted readings, shape (n_poses, n_wires) [m]."""
        # the system was checked at build time: its own methods, not the checking front
        return self.rig_at(x).readings(self._tcp(self.robot_part(x)))

    def raw_residuals(self, x: ArrayLike) -> Array:
        return (self.readings - self.predicted(x))[self.valid]

    def without_poses(self, drop: ArrayLike) -> ResidualModel:
        keep = ~np.asarray(drop, dtype=bool)
        options = dict(self.build_options)
        if options.get("counts") is not None:
            options["counts"] = options["counts"][keep]
        model = self._same_options(
            WireModel.build(
                self.robot,
                self.q[keep],
                self.readings[keep],
                self.rig_at(self.x0),
                **options,
            )
        )
        return model.with_covariates(self.kept_covariates(keep))

    def _reference_point(self) -> list[int] | None:
        """Columns of a reference point in the base frame (a ball-bar's pivot) when the
        system places itself by one, else None (a rig placement ``rig.*``)."""
        if isinstance(self.rig, WireRig) or len(self.frame_names) != 3:
            return None
        if [n.rsplit(".", 1)[-1] for n in self.frame_names] != ["x", "y", "z"]:
            return None
        return [self.layout.index(n) for n in self.frame_names]

    def tcp_jacobian(self, x: ArrayLike, q: ArrayLike) -> Array:
        """As :meth:`ResidualModel.tcp_jacobian`; a reference point in the base frame (the
        pivot) moves the TCP relative to it the other way: its columns are −I."""
        out = super().tcp_jacobian(x, q)
        idx = self._reference_point()
        if idx is not None:
            out[:, :, idx] = -np.eye(3)
        return out

    def frame_motion(self, x: ArrayLike) -> Array:
        """As :meth:`ResidualModel.frame_motion`; for a reference point in the base frame
        the shift ``P_o(x0) − P_o(x)``."""
        idx = self._reference_point()
        if idx is None:
            return super().frame_motion(x)
        out = np.eye(4)
        out[:3, 3] = self.x0[idx] - np.asarray(x, dtype=float)[idx]
        return out

    def residuals(self, x: ArrayLike) -> Array:
        r = np.where(self.valid, self.readings - self.predicted(x), 0.0)
        if self.whiteners is not None:
            r = np.einsum("nij,nj->ni", self.whiteners, r)
        return r[self.valid]

    def jacobian(self, x: ArrayLike) -> Array:
        return self._jacobian(x, None)

    def jacobian_columns(self, x: ArrayLike, cols: NDArray[np.intp]) -> Array:
        """``jacobian(x)[:, cols]`` without the robot's part when no column is the
        robot's (the instrument's registration)."""
        return self._jacobian(x, np.asarray(cols, dtype=np.intp))

    def _jacobian(self, x: ArrayLike, cols: NDArray[np.intp] | None) -> Array:
        xv = np.asarray(x, dtype=float)
        memo = self.__dict__.get("_jac_memo")
        if memo is not None and memo[0] == xv.tobytes():  # the whole Jacobian at this x
            return memo[1].copy() if cols is None else memo[1][:, cols]
        out = self._jacobian_at(xv, cols)
        if cols is None and out.size <= _JAC_MEMO_MAX:
            # the identifiability analysis' Jacobian at the start, where the fit's first
            # step asks for its columns again
            object.__setattr__(self, "_jac_memo", (xv.tobytes(), out.copy()))
        return out

    def _jacobian_at(self, xv: Array, cols: NDArray[np.intp] | None) -> Array:
        xr = self.robot_part(xv)
        n = xr.size
        _, d_point, d_rig = self.rig_at(xv).jacobians(self._tcp(xr))
        if cols is None or np.any(cols < n):
            jr = parameter_jacobian(self.robot, self.q, xr, covariates=self.covariates)
            d_robot = np.einsum("nki,nip->nkp", d_point, jr)
            full = -np.concatenate([d_robot, d_rig], axis=2)
        else:  # the robot's columns are not asked for: left at zero
            full = np.zeros((*d_rig.shape[:2], n + d_rig.shape[2]))
            full[:, :, n:] = -d_rig
        if self.whiteners is not None:
            # the whole width, as the columns' values must not depend on which are asked
            full = np.einsum(
                "nij,njp->nip", self.whiteners, np.where(self.valid[..., None], full, 0.0)
            )
        return full[self.valid] if cols is None else full[self.valid][:, cols]


def _check_rig(rig: object, name: str) -> None:
    if isinstance(rig, type) or not isinstance(rig, MeasurementSystem):
        raise DataError(
            f"{name} model: rig: expected a WireRig or another measurement system "
            f"(BallBar, PointSystem), got {type(rig).__name__}"
        )


def _pose_whiteners(
    robot,
    q: Array,
    rig: MeasurementSystem,
    valid: NDArray[np.bool_],
    sigma,
    point_variance: float,
    counts: ArrayLike | None = None,
) -> tuple[Array, float]:
    """Per-pose inverse Cholesky factors of the reading covariance scaled to its mean
    variance (class docstring), and that mean variance [m²]. ``counts`` (n_poses,): the
    readings each pose's averaged values are the mean of (its covariance is 1/k of one
    visit's); None: one each."""
    k = rig.n_readings
    s = np.asarray(sigma, dtype=float)
    if s.shape not in ((), (k,)):
        raise DataError(
            f"reading_sigma: expected one value or {k} (one per reading of {rig.name!r}), "
            f"got {s.size}"
        )
    s = np.broadcast_to(s, (k,))
    try:
        v = float(point_variance)
    except (TypeError, ValueError):
        raise DataError(
            f"point_variance: expected a number >= 0 [m²], got {point_variance!r}"
        ) from None
    if not (np.all(np.isfinite(s)) and np.all(s >= 0)) or not (np.isfinite(v) and v >= 0):
        raise DataError("reading_sigma and point_variance must be finite and >= 0")
    point_variance = v
    _, g, _ = rig_jacobians(rig, tcp_positions(robot, q))  # (n, k, 3), nominal geometry
    same = np.equal.outer(rig.occasions, rig.occasions)
    cov = np.einsum("nia,nja->nij", g, g) * point_variance * same + np.diag(s**2)
    if counts is not None:
        per_pose = np.asarray(counts, dtype=float)
        if per_pose.shape != (q.shape[0],) or not np.all(per_pose >= 1):
            raise DataError(f"counts: expected {q.shape[0]} reading counts >= 1 (one per pose)")
        cov = cov / per_pose[:, None, None]
    scale = float(np.mean(np.diagonal(cov, axis1=1, axis2=2)[valid]))
    if not scale > 0:
        raise DataError("reading_sigma and point_variance are all zero: nothing to weight by")
    cov = cov / scale
    out = np.zeros_like(cov)
    for pattern in np.unique(valid, axis=0):  # a few reading patterns (S3: routings missing)
        rows = np.all(valid == pattern, axis=1)
        idx = np.flatnonzero(pattern)
        sub = cov[np.ix_(rows, idx, idx)]
        try:
            chol = np.linalg.cholesky(sub)
        except np.linalg.LinAlgError:
            raise DataError("the reading covariance is not positive definite") from None
        inv = np.linalg.inv(chol)
        block = np.zeros((int(rows.sum()), k, k))
        block[:, idx[:, None], idx[None, :]] = inv
        out[rows] = block
    return out, scale


def point_distance_model(
    robot,
    q: ArrayLike,
    readings: ArrayLike,
    rig: MeasurementSystem,
    *,
    sigma: float | None = None,
    reading_sigma: float | ArrayLike | None = None,
    point_variance: float = 0.0,
    counts: ArrayLike | None = None,
) -> WireModel:
    """The paper's eq. (6)–(7) on a single-wire rig: P_o (the wire's ``anchor``, in the rig
    frame, which the placement maps into the base frame) and the zero offset are identified
    with the DH errors; the placement itself stays as given. On another one-reading system
    (a ball-bar) its own default parameters (the pivot and the offset) are identified.

    ``j1.theta`` is fixed by default: turning the robot about its first axis and P_o with it
    leaves every wire length unchanged except for the small pulley-wrap change of the fixed
    swivel axis, so the data barely see it (condition numbers of 10⁴ and more); fixing it
    defines the azimuth of the base frame. Free it explicitly to see that in the report.
    """
    _check_rig(rig, "point-distance")
    rd = _floats(readings, "point-distance model: readings")
    if rd.ndim == 1:
        rd = rd[:, None]
    if rig.n_readings != 1:
        raise DataError(
            "model 'point-distance' is for a single-wire rig or a ball-bar; "
            + (
                f"rig {rig.name!r} has {rig.n_readings} wires"
                if isinstance(rig, WireRig)
                else f"{rig.kind} {rig.name!r} has {rig.n_readings} readings"
            )
            + " (use 'wire')"
        )
    if not isinstance(rig, WireRig):
        return WireModel.build(
            robot,
            q,
            rd,
            rig,
            sigma=sigma,
            default_free=(*DH_PATTERNS, *TOOL_PATTERNS, *rig.default_free),
            default_fix=("j1.theta",),
            name="point-distance",
            reading_sigma=reading_sigma,
            point_variance=point_variance,
            counts=counts,
        )
    wire = rig.wires[0]
    return WireModel.build(
        robot,
        q,
        rd,
        rig,
        sigma=sigma,
        default_free=(
            *DH_PATTERNS,
            *TOOL_PATTERNS,
            f"{wire.name}.anchor.*",
            f"{wire.name}.offset",
        ),
        default_fix=("j1.theta",),
        name="point-distance",
        reading_sigma=reading_sigma,
        point_variance=point_variance,
        counts=counts,
        frame_names=tuple(f"{wire.name}.anchor.{c}" for c in "xyz"),
    )
