"""The :class:`CalibrationResult` and its residual statistics."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, WirecalError
from wirecal.identification._identifiability import Identifiability
from wirecal.identification._models import ResidualModel
from wirecal.identification._pairs_stats import DENSE_PAIRS, PairResiduals, pair_residual_pass
from wirecal.kinematics import RobotModel, parameter_jacobian

Array = NDArray[np.float64]

#: What the residuals of each model are, for tables and the result file.
QUANTITIES = {
    "position": "position residual",
    "distance": "distance residual",
    "distance-all": "distance residual",
    "point-distance": "wire reading residual",
    "wire": "wire reading residual",
}


@dataclass(frozen=True)
class ResidualStats:
    """Residual statistics [m]: RMS and max |r| over rows, RMS per pose."""

    rms: float
    max_abs: float
    per_pose_rms: Array

    @classmethod
    def of(cls, r: Array, row_pose: NDArray[np.intp], n_poses: int) -> ResidualStats:
        if np.shape(row_pose) != np.shape(r):
            raise DataError(
                f"residual statistics: {np.size(r)} residuals for {np.size(row_pose)} row poses"
            )
        sq = np.bincount(row_pose, weights=r**2, minlength=n_poses)
        cnt = np.bincount(row_pose, minlength=n_poses)
        with np.errstate(invalid="ignore", divide="ignore"):
            per_pose = np.sqrt(sq / cnt)
        return cls(float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), per_pose)

    @classmethod
    def of_model(cls, r: Array, model: ResidualModel) -> ResidualStats:
        """:meth:`of` with the model's rows: the pose a row is counted under is its last
        (the later pose of a pair; the all-pairs model forms its pairs for this)."""
        return cls.of(r, model.row_poses()[:, -1], model.n_poses)


@dataclass(frozen=True)
class CalibrationResult:
    """Everything identification found, in SI units.

    Attributes
    ----------
    x : ndarray, shape (n_params,)
        Identified values (nominal for parameters not identified) [m, rad].
    std : ndarray, shape (n_params,)
        Standard deviations ``sqrt(diag(σ̂² (J_bᵀJ_b)⁻¹))``; NaN outside the base set.
    covariance : ndarray, shape (rank, rank)
        Of the base-set parameters, in layout order of ``identifiability.identifiable``.
    identifiability : Identifiability
        Of the data the final fit used: after outlier poses are removed the analysis runs
        again, and what only they excited is fixed (its ``reason`` says so).
    before, after : ResidualStats
        Residuals of the nominal and the calibrated robot, each with the measurement frame
        and instrument fitted to it on the same data (``registration``): RMS and max over
        the rows of the final fit, per pose over every pose.
    registration : str
        How ``before`` and ``after`` were registered, the same for both.
    quantity : str
        What the residuals are (``position residual``, ``distance residual``,
        ``wire reading residual``).
    sigma_hat : float
        ``sqrt(SSR / (m − r))`` [m].
    chi2 : dict or None
        ``{"statistic", "dof", "p_value", "ratio", "interpretation"}`` of SSR/σ² against the
        stated noise (:func:`chi2_test`).
    outlier_poses : ndarray of int
        0-based indices of the poses (rows of ``model.q``) flagged by a robust fit and left
        out of the final fit. Files and the command line name them by file line instead.
    tolerances : ndarray, shape (n_params,)
        Tolerance of each parameter [m, rad or 1] (:mod:`wirecal.identification` plausibility).
    change_checked : ndarray of bool, shape (n_params,)
        Whether the change of a parameter is checked against its tolerance.
    residuals : ndarray
        The residual rows at ``x`` [m], every pose's; for the all-pairs distance model
        above ``DENSE_PAIRS`` pairs (1,000 poses) empty: ``pair_residuals`` summarises them.
    ssr, n_rows : float, int
        Sum of squared residuals [m²] and number of rows of the final fit.
    pair_residuals : PairResiduals or None
        All-pairs distance model: the statistics of every pair's residual at ``x`` (per
        pose, the worst pairs), computed without the list; None for the other models.
    """

    model: ResidualModel
    x: Array
    std: Array
    covariance: Array
    identifiability: Identifiability
    before: ResidualStats
    after: ResidualStats
    residuals: Array
    sigma_hat: float
    dof: int
    chi2: dict | None
    correlations: tuple[tuple[str, str, float], ...]
    observability_o1: float
    outlier_poses: NDArray[np.intp]
    success: bool
    status: int
    message: str
    nfev: int
    method: str
    loss: str
    tolerances: Array
    change_checked: NDArray[np.bool_]
    registration: str = ""
    quantity: str = ""
    x_before: Array | None = None
    ssr: float = float("nan")
    n_rows: int = 0
    pair_residuals: PairResiduals | None = None

    @property
    def layout(self):
        return self.model.layout

    @property
    def robot(self) -> RobotModel:
        """The calibrated robot."""
        return self.model.robot_at(self.x)

    @property
    def identified_names(self) -> list[str]:
        return self.layout.names_where(self.identifiability.identifiable)

    @property
    def outlier_pose_indices(self) -> NDArray[np.intp]:
        """Same as ``outlier_poses``: 0-based pose indices (rows of ``model.q``)."""
        return self.outlier_poses

    def values(self) -> dict[str, float]:
        return self.layout.unpack(self.x)

    def plausibility(self, tolerances: Mapping[str, object] | None = None):
        """:func:`wirecal.identification.plausibility` of this result."""
        from wirecal.identification._plausibility import plausibility

        return plausibility(self, tolerances)

    def _axes(self, q: ArrayLike) -> Array:
        """``q`` checked as finite axis values of the model's robot (DataError otherwise)."""
        robot = self.model.robot
        try:
            qa = robot.check_axes(q)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, WirecalError):
                raise
            raise DataError(f"q: expected axis values (n_poses, {robot.n_axes}): {exc}") from None
        if not np.all(np.isfinite(qa)):
            raise DataError("q: axis values must be finite numbers")
        return qa

    def robot_covariance(self, q: ArrayLike) -> tuple[Array, Array]:
        """∂TCP/∂(identified robot parameters) at ``q``, shape (n, 3, r_robot), and their
        covariance (r_robot, r_robot): the inputs of every TCP error prediction."""
        robot = self.model.robot
        qa = self._axes(q)
        ident = np.flatnonzero(self.identifiability.identifiable)
        robot_cols = ident[ident < self.model.n_robot]
        sel = np.isin(ident, robot_cols)
        cov = self.covariance[np.ix_(sel, sel)]
        jp = parameter_jacobian(robot, qa, self.model.robot_part(self.x))[:, :, robot_cols]
        return jp, cov

    def tcp_in_given_frame(self, q: ArrayLike) -> Array:
        """Calibrated TCP positions [m], shape (n, 3), in the base frame that the measurement
        frame *as given* defines (``model.frame_motion``): the frame carries what trades with
        the robot's base, so this is where the instrument, placed as given, sees the TCP —
        the comparison to make with a truth in a simulation whose placement is the given one.
        """
        from wirecal.geometry import transform_points
        from wirecal.kinematics import tcp_positions

        qa = self._axes(q)
        return transform_points(self.model.frame_motion(self.x), tcp_positions(self.robot, qa))

    def predicted_tcp_error(self, q: ArrayLike, *, relative_to_frame: bool = False) -> Array:
        """Predicted RMS TCP position error per pose, ``sqrt(tr(J_p C J_pᵀ))`` [m].

        By default the TCP in the robot's base frame: only the robot's base-set parameters
        enter (the accuracy of compensation in the base frame). With ``relative_to_frame``,
        the TCP relative to the measurement frame (``model.tcp_jacobian``): the frame's
        base-set parameters enter too — the error of :meth:`tcp_in_given_frame`, which is
        what a comparison through the identified frame sees.
        """
        qa = self._axes(q)
        if not relative_to_frame:
            jp, cov = self.robot_covariance(qa)
        else:
            ident = np.flatnonzero(self.identifiability.identifiable)
            jp, cov = self.model.tcp_jacobian(self.x, qa)[:, :, ident], self.covariance
        var = np.einsum("nip,pq,niq->n", jp, cov, jp)
        return np.sqrt(np.maximum(var, 0.0))


def pair_fit_statistics(
    model: ResidualModel, fit_model: ResidualModel, x_before: Array, x: Array
) -> tuple[ResidualStats, ResidualStats, Array, tuple[float, int], PairResiduals]:
    """All-pairs distance model (``_pairs_stats``): ``before`` and ``after`` (RMS and max over
    the final fit's rows, per pose over every pose's), the residual list of every pose when
    it has at most ``DENSE_PAIRS`` rows (else empty), the final fit's (SSR, rows), and the
    summary of every pose's pairs at ``x`` — one pass over the pairs per model."""
    # every pose's rows, filled by its pass (the dense model's order) when listed
    r = np.empty(model.n_residuals if model.n_residuals <= DENSE_PAIRS else 0)
    passes: dict[str, list[PairResiduals]] = {}
    for key, mdl in (("all", model), ("fit", fit_model)):
        if key == "fit" and mdl is model:
            passes["fit"] = passes["all"]
            continue
        pts = [mdl.model_points(x_before), mdl.model_points(x)]  # type: ignore[attr-defined]
        out = r if key == "all" and r.size else None
        passes[key] = pair_residual_pass(pts, mdl.points, mdl._point_cov(), rows_out=out)  # type: ignore[attr-defined]
    (fb, fa), (eb, ea) = passes["fit"], passes["all"]
    before = ResidualStats(fb.rms, fb.max_abs, eb.per_pose_rms)
    after = ResidualStats(fa.rms, fa.max_abs, ea.per_pose_rms)
    return before, after, r, (fa.ssr, fa.n_pairs), ea
