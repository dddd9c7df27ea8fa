"""The identification solve: mask, identifiability, ``scipy.optimize.least_squares``,
robust refit with outlier flags, covariance and the :class:`CalibrationResult`.

Front door in the manner of ``least_squares``: options are strings checked up front;
non-convergence is a field of the result, not an exception.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.stats
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._identifiability import (
    Identifiability,
    analyse_identifiability,
    parameter_units,
)
from wirecal.identification._models import ResidualModel
from wirecal.kinematics import RobotModel, parameter_jacobian

Array = NDArray[np.float64]

METHODS = ("trf", "lm")
LOSSES = ("linear", "soft_l1", "huber", "cauchy")


@dataclass(frozen=True)
class ResidualStats:
    """Residual statistics [m]: RMS and max |r| over rows, RMS per pose."""

    rms: float
    max_abs: float
    per_pose_rms: Array

    @classmethod
    def of(cls, r: Array, row_pose: NDArray[np.intp], n_poses: int) -> ResidualStats:
        sq = np.bincount(row_pose, weights=r**2, minlength=n_poses)
        cnt = np.bincount(row_pose, minlength=n_poses)
        with np.errstate(invalid="ignore", divide="ignore"):
            per_pose = np.sqrt(sq / cnt)
        return cls(float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), per_pose)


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
    sigma_hat : float
        ``sqrt(SSR / (m − r))`` [m].
    chi2 : dict or None
        ``{"statistic", "dof", "p_value", "ratio"}`` of SSR/σ² against the stated noise.
    outlier_poses : ndarray of int
        Poses (0-based) flagged after a robust fit and left out of the final fit.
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

    def values(self) -> dict[str, float]:
        return self.layout.unpack(self.x)

    def robot_covariance(self, q: ArrayLike) -> tuple[Array, Array]:
        """∂TCP/∂(identified robot parameters) at ``q``, shape (n, 3, r_robot), and their
        covariance (r_robot, r_robot): the inputs of every TCP error prediction."""
        robot = self.model.robot
        qa = robot.check_axes(q)
        ident = np.flatnonzero(self.identifiability.identifiable)
        robot_cols = ident[ident < self.model.n_robot]
        sel = np.isin(ident, robot_cols)
        cov = self.covariance[np.ix_(sel, sel)]
        jp = parameter_jacobian(robot, qa, self.model.robot_part(self.x))[:, :, robot_cols]
        return jp, cov

    def predicted_tcp_error(self, q: ArrayLike) -> Array:
        """Predicted RMS TCP position error per pose, ``sqrt(tr(J_p C J_pᵀ))`` [m].

        Only the robot's base-set parameters enter; the measurement-frame parameters
        describe the instrument, not the robot.
        """
        jp, cov = self.robot_covariance(q)
        var = np.einsum("nip,pq,niq->n", jp, cov, jp)
        return np.sqrt(np.maximum(var, 0.0))


def flag_outlier_poses(model: ResidualModel, x: ArrayLike, k: float) -> NDArray[np.intp]:
    """Poses whose residuals exceed ``k`` robust σ, found one at a time (0-based, sorted).

    σ is 1.4826 × the median absolute deviation of the model's raw (unwhitened) residuals.
    The worst pose — by the RMS of every residual row that involves it (a distance involves
    two poses) — is flagged and its rows set aside, then the next, until none exceeds k σ:
    a bad point raises the pairs of its partners too, and must not take them along.
    """
    r = np.asarray(model.raw_residuals(x), dtype=float)
    involved = model.row_poses()
    sig = max(1.4826 * float(np.median(np.abs(r - np.median(r)))), 1e-15)
    alive = np.ones(r.size, dtype=bool)
    flagged: list[int] = []
    while alive.any() and len(flagged) < model.n_poses:
        sq = np.zeros(model.n_poses)
        cnt = np.zeros(model.n_poses)
        for col in involved.T:
            np.add.at(sq, col[alive], r[alive] ** 2)
            np.add.at(cnt, col[alive], 1.0)
        stat = np.sqrt(np.divide(sq, cnt, out=np.zeros_like(sq), where=cnt > 0))
        worst = int(np.argmax(stat))
        if stat[worst] <= k * sig:
            break
        flagged.append(worst)
        alive &= ~np.any(involved == worst, axis=1)
    return np.array(sorted(flagged), dtype=np.intp)


def free_mask(
    model: ResidualModel,
    free: str | Iterable[str] | None = None,
    fix: str | Iterable[str] | None = None,
) -> NDArray[np.bool_]:
    """The free parameters of ``model``: its default set (less its default fix) or ``free``,
    less ``fix``; glob patterns. Raises DataError when nothing is left free."""
    if free is None:
        mask = model.layout.mask(free=model.default_free)
        if model.default_fix:
            mask &= ~model.layout.select(model.default_fix)
    else:
        mask = model.layout.mask(free=free)
    if fix is not None:
        mask &= ~model.layout.select(fix)
    if not mask.any():
        raise DataError(f"{model.name} model: no free parameters (check --free/--fix)")
    return mask


def calibrate(
    model: ResidualModel,
    *,
    free: str | Iterable[str] | None = None,
    fix: str | Iterable[str] | None = None,
    method: str = "trf",
    loss: str = "linear",
    f_scale: float | None = None,
    outlier_k: float = 4.0,
    max_nfev: int | None = None,
    rtol: float = 1e-8,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    tol: float = 1e-14,
) -> CalibrationResult:
    """Identify the free, identifiable parameters of ``model``.

    Parameters
    ----------
    free, fix : glob patterns
        The free set (the model's default when ``None``) minus ``fix``; applied before the
        identifiability analysis.
    method : {'trf', 'lm'}
        Trust-region reflective (bounds allowed) or Levenberg–Marquardt.
    loss : {'linear', 'soft_l1', 'huber', 'cauchy'}
        A robust loss runs a robust fit first (trf), flags poses whose residuals exceed
        ``outlier_k`` robust σ (:func:`flag_outlier_poses`), then fits the linear loss on
        the model rebuilt without those poses (``model.without_poses``), i.e. as if they
        had never been measured.
    f_scale : float, optional
        Soft margin of the robust loss [m]; default 3 × the stated noise, else 1 mm.
    bounds : (lower, upper), optional
        Bounds on the *full* parameter vector (trf only); the nominal start must lie
        inside them.
    tol : float
        ``ftol = xtol = gtol`` of ``least_squares``. scipy's default 1e-8 is an absolute
        gradient test that stops trf after two or three steps, 1e-9 short of convergence
        on noise-free data; the parameters converge to ~1e-15 with this default.
    """
    if method not in METHODS:
        raise DataError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if loss not in LOSSES:
        raise DataError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}")
    if bounds is not None and method == "lm":
        raise DataError("bounds need method 'trf' (Levenberg–Marquardt takes none)")
    if f_scale is not None and not f_scale > 0:
        raise DataError(f"f_scale must be > 0 m, got {f_scale}")
    if max_nfev is not None and max_nfev < 1:
        raise DataError(f"max_nfev must be >= 1, got {max_nfev}")
    if not (outlier_k > 0 and tol > 0 and rtol > 0):
        raise DataError("outlier_k, tol and rtol must be > 0")
    mask = free_mask(model, free, fix)
    x0 = model.x0.copy()
    j0 = model.structural_jacobian(x0)
    ident = analyse_identifiability(j0, model.layout, mask, rtol=rtol)
    cols = np.flatnonzero(ident.identifiable)
    m = model.n_residuals
    if m <= cols.size:
        raise DataError(
            f"{model.name} model: {m} residuals for {cols.size} identifiable parameters; "
            "measure more poses"
        )
    units = parameter_units(model.layout)
    r0 = model.residuals(x0)
    before = ResidualStats.of(r0, model.row_pose, model.n_poses)

    lb = np.full(cols.size, -np.inf)
    ub = np.full(cols.size, np.inf)
    if bounds is not None:
        lo, hi = (np.asarray(b, dtype=float) for b in bounds)
        for name, b in (("lower", lo), ("upper", hi)):
            if b.shape not in ((), x0.shape):
                raise DataError(
                    f"bounds: {name} bound must be a number or {x0.size} values (one per "
                    f"parameter of the {model.name} model), got shape {b.shape}"
                )
        lo, hi = np.broadcast_to(lo, x0.shape), np.broadcast_to(hi, x0.shape)
        bad = np.flatnonzero(mask & ~(lo < hi))  # also catches NaN
        if bad.size:
            raise DataError(
                f"bounds: {model.layout.names[bad[0]]} needs lower < upper, got "
                f"[{lo[bad[0]]}, {hi[bad[0]]}]"
            )
        outside = np.flatnonzero(mask & ((x0 < lo) | (x0 > hi)))
        if outside.size:
            raise DataError(
                f"bounds: the nominal value of {model.layout.names[outside[0]]} lies outside "
                "its bounds"
            )
        lb, ub = lo[cols], hi[cols]

    def run(mdl: ResidualModel, loss_: str, meth: str, start: Array):
        def fun(z: Array) -> Array:
            x = x0.copy()
            x[cols] = z
            return mdl.residuals(x)

        def jac(z: Array) -> Array:
            x = x0.copy()
            x[cols] = z
            return mdl.jacobian(x)[:, cols]

        kw = {}
        if loss_ != "linear":
            kw = {"loss": loss_, "f_scale": scale}
        if meth == "trf":
            kw["bounds"] = (lb, ub)
        return scipy.optimize.least_squares(
            fun,
            start,
            jac=jac,
            method=meth,
            x_scale=units[cols],
            max_nfev=max_nfev,
            ftol=tol,
            xtol=tol,
            gtol=tol,
            **kw,
        )

    fit_model = model
    outliers = np.zeros(0, dtype=np.intp)
    start = x0[cols]
    if loss != "linear":
        scale = f_scale if f_scale is not None else 3 * (model.sigma or 1e-3 / 3)
        robust = run(model, loss, "trf", start)
        x_robust = x0.copy()
        x_robust[cols] = robust.x
        outliers = flag_outlier_poses(model, x_robust, outlier_k)
        if outliers.size:
            # the final fit is on the data as if those poses had never been measured
            drop = np.zeros(model.n_poses, dtype=bool)
            drop[outliers] = True
            fit_model = model.without_poses(drop)
            if fit_model.n_residuals <= cols.size:
                raise DataError(
                    f"{model.name} model: {outliers.size} of {model.n_poses} poses flagged as "
                    f"outliers leave {fit_model.n_residuals} residuals for {cols.size} "
                    "identifiable parameters; raise outlier_k or measure more poses"
                )
        start = robust.x
    sol = run(fit_model, "linear", method, start)
    x = x0.copy()
    x[cols] = sol.x
    r_all = model.residuals(x)  # every pose, outliers included, for the report
    r = fit_model.residuals(x)
    jb = fit_model.jacobian(x)[:, cols]
    m_used = r.size
    dof = m_used - cols.size
    ssr = float(r @ r)
    sigma_hat = float(np.sqrt(ssr / dof)) if dof > 0 else np.nan
    # (JᵀJ)⁻¹ through the SVD of the scaled Jacobian for conditioning
    js = jb * units[cols]
    u_svd, s, vt = np.linalg.svd(js, full_matrices=False)
    inv_scaled = (vt.T / s**2) @ vt
    cov = sigma_hat**2 * inv_scaled * np.outer(units[cols], units[cols])
    noise_dof = float(dof)
    noise = fit_model.noise_map(x)
    if noise is not None and dof > 0:
        # Residuals that share measurement errors (r ≈ D ε, ε iid with variance σ_ε²): the
        # sandwich covariance (JᵀJ)⁻¹ Jᵀ D Dᵀ J (JᵀJ)⁻¹ σ_ε², with σ_ε² from
        # E[SSR] = σ_ε² tr(P D Dᵀ), P the projector off the columns of J.
        d_used = noise
        dt_u = (d_used.T @ u_svd).T  # Uᵀ D, (r, q)
        noise_dof = float(d_used.multiply(d_used).sum() - np.sum(dt_u**2))
        sigma_eps2 = ssr / noise_dof
        a_scaled = (vt.T / s) @ dt_u  # (JᵀJ)⁻¹ Jᵀ D in scaled parameters
        cov = sigma_eps2 * (a_scaled @ a_scaled.T) * np.outer(units[cols], units[cols])
    std = np.full(x.shape, np.nan)
    std[cols] = np.sqrt(np.diag(cov))
    d = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(d, d)
    names = model.layout.names
    pairs = tuple(
        (names[cols[i]], names[cols[j]], float(corr[i, j]))
        for i in range(cols.size)
        for j in range(i + 1, cols.size)
        if abs(corr[i, j]) > 0.9
    )
    o1 = float(np.exp(np.mean(np.log(s))) / np.sqrt(m_used)) if s.size else np.nan
    chi2 = None
    if model.sigma and dof > 0:
        # with shared errors the stated sigma is that of the underlying measurements (the
        # point coordinates) and the expected SSR/σ² is tr(P D Dᵀ), the effective dof
        stat = ssr / model.sigma**2
        chi2 = {
            "statistic": float(stat),
            "dof": float(noise_dof) if noise is not None else int(dof),
            "p_value": float(scipy.stats.chi2.sf(stat, noise_dof)),
            "ratio": float(stat / noise_dof),
        }
    # per-pose RMS over every row (flagged poses show their large residuals); RMS and max
    # over the rows the final fit used
    per_pose = ResidualStats.of(r_all, model.row_pose, model.n_poses).per_pose_rms
    after = ResidualStats(float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), per_pose)
    return CalibrationResult(
        model=model,
        x=x,
        std=std,
        covariance=cov,
        identifiability=ident,
        before=before,
        after=after,
        residuals=r_all,
        sigma_hat=sigma_hat,
        dof=dof,
        chi2=chi2,
        correlations=pairs,
        observability_o1=o1,
        outlier_poses=outliers,
        success=bool(sol.success),
        status=int(sol.status),
        message=str(sol.message),
        nfev=int(sol.nfev),
        method=method,
        loss=loss,
    )
