"""The identification solve: mask, identifiability, ``scipy.optimize.least_squares``,
robust refit with outlier flags, covariance and the :class:`CalibrationResult`.

Front door in the manner of ``least_squares``: options are strings checked up front;
non-convergence is a field of the result, not an exception.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import replace

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._identifiability import (
    Identifiability,
    analyse_identifiability,
    parameter_class,
    parameter_units,
)
from wirecal.identification._models import ResidualModel
from wirecal.identification._plausibility import resolve_tolerances
from wirecal.identification._result import (
    QUANTITIES,
    CalibrationResult,
    ResidualStats,
    chi2_test,
)

Array = NDArray[np.float64]

METHODS = ("trf", "lm")
LOSSES = ("linear", "soft_l1", "huber", "cauchy")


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


def _check_model(model: object) -> ResidualModel:
    if not isinstance(model, ResidualModel):
        raise DataError(f"model: expected a residual model, got {type(model).__name__}")
    return model


def _patterns(value: object, what: str) -> str | list[str] | None:
    if value is None or isinstance(value, str):
        return value
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise DataError(
            f"{what}: expected glob patterns (str or list of str), got {value!r}"
        ) from None
    if not all(isinstance(p, str) for p in items):
        raise DataError(f"{what}: expected glob patterns (str or list of str), got {value!r}")
    return items


def free_mask(
    model: ResidualModel,
    free: str | Iterable[str] | None = None,
    fix: str | Iterable[str] | None = None,
    *,
    tcp_only: bool = False,
) -> NDArray[np.bool_]:
    """The free parameters of ``model``: its default set (less its default fix) or ``free``,
    less ``fix``; glob patterns.

    ``tcp_only``: of the default set only the tool and the measurement frame and
    instrument (and the base when it is measured) — the robot's joints stay as given, as in
    a controller's TCP routine. Raises DataError when nothing is left free.
    """
    model = _check_model(model)
    free = _patterns(free, "free")
    fix = _patterns(fix, "fix")
    if not isinstance(tcp_only, bool | np.bool_):
        raise DataError(f"tcp_only: expected True or False, got {tcp_only!r}")
    if tcp_only and free is not None:
        raise DataError("tcp_only frees the tool and the frame: give it or a free list, not both")
    if free is None:
        mask = model.layout.mask(free=model.default_free)
        if model.default_fix:
            mask &= ~model.layout.select(model.default_fix)
    else:
        mask = model.layout.mask(free=free)
    if tcp_only:
        mask &= np.array([parameter_class(n) != "joint" for n in model.layout.names])
    if fix is not None:
        mask &= ~model.layout.select(fix)
    if not mask.any():
        raise DataError(f"{model.name} model: no free parameters (check the free and fix lists)")
    return mask


def _positive(name: str, value: object, *, integer: bool = False) -> None:
    ok_type = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, bool) or not isinstance(value, ok_type):
        raise DataError(f"{name}: expected a {'whole ' if integer else ''}number, got {value!r}")
    if not (math.isfinite(float(value)) and value > 0):
        raise DataError(f"{name}: expected a finite number > 0, got {value!r}")


def _registration_text(model: ResidualModel, reg_names: list[str]) -> str:
    if not reg_names:
        if model.name.startswith("distance"):
            return "none: distances do not depend on the measurement frame"
        return "given frame (no frame or instrument parameter fitted)"
    kinds = []
    if any(parameter_class(n) == "base" for n in reg_names):
        kinds.append("robot base")
    frame = set(model.frame_names)
    if any(n in frame for n in reg_names):
        kinds.append("measurement frame")
    if any(parameter_class(n) == "instrument" and n not in frame for n in reg_names):
        kinds.append("instrument parameters")
    return " and ".join(kinds) + " fitted with each robot on the calibration data"


def calibrate(
    model: ResidualModel,
    *,
    free: str | Iterable[str] | None = None,
    fix: str | Iterable[str] | None = None,
    tcp_only: bool = False,
    tolerances: Mapping[str, float] | None = None,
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
        The free set (the model's default when ``None``: DH, tool, frame and instrument)
        minus ``fix``; applied before the identifiability analysis.
    tcp_only : bool
        Free only the tool and the measurement frame/instrument of the default set
        (:func:`free_mask`): a TCP calibration with the robot as given.
    tolerances : mapping, optional
        Parameter names or glob patterns → tolerance [m, rad or 1], on top of the defaults
        (5 mm, 1°, 1e-3) and the robot's own ``tolerances`` (see ``plausibility``).
    method : {'trf', 'lm'}
        Trust-region reflective (bounds allowed) or Levenberg–Marquardt.
    loss : {'linear', 'soft_l1', 'huber', 'cauchy'}
        A robust loss runs a robust fit first (trf), flags poses whose residuals exceed
        ``outlier_k`` robust σ (:func:`flag_outlier_poses`), then fits the linear loss on
        the model rebuilt without those poses (``model.without_poses``), i.e. as if they
        had never been measured. The identifiability analysis runs again on those data:
        a parameter only the flagged poses excited is fixed, not solved.
    f_scale : float, optional
        Soft margin of the robust loss [m]; default 3 × the stated noise, else 1 mm.
    bounds : (lower, upper), optional
        Bounds on the *full* parameter vector (trf only); the nominal start must lie
        inside them.
    tol : float
        ``ftol = xtol = gtol`` of ``least_squares``. scipy's default 1e-8 is an absolute
        gradient test that stops trf after two or three steps, 1e-9 short of convergence
        on noise-free data; the parameters converge to ~1e-15 with this default.

    Notes
    -----
    ``before`` and ``after`` are registered alike: the frame, base (when measured) and
    instrument parameters of the base set are fitted once with the nominal robot and once,
    jointly, with the calibrated one, on the rows of the final fit.
    """
    model = _check_model(model)
    if not isinstance(method, str) or method not in METHODS:
        raise DataError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if not isinstance(loss, str) or loss not in LOSSES:
        raise DataError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}")
    if bounds is not None and method == "lm":
        raise DataError("bounds need method 'trf' (Levenberg–Marquardt takes none)")
    if f_scale is not None:
        _positive("f_scale [m]", f_scale)
    if max_nfev is not None:
        _positive("max_nfev", max_nfev, integer=True)
    for name, value in (("outlier_k", outlier_k), ("tol", tol), ("rtol", rtol)):
        _positive(name, value)
    mask = free_mask(model, free, fix, tcp_only=tcp_only)
    tol_si, change_checked = resolve_tolerances(
        model.layout,
        model.n_robot,
        dict(getattr(model.robot, "tolerances", ()) or ()),
        tolerances,
        base_measured=model.base == "measured",
    )
    x0 = model.x0.copy()
    ident = analyse_identifiability(model.structural_jacobian(x0), model.layout, mask, rtol=rtol)
    cols = np.flatnonzero(ident.identifiable)
    m = model.n_residuals
    if m <= cols.size:
        raise DataError(
            f"{model.name} model: {m} residuals for {cols.size} identifiable parameters; "
            "measure more poses"
        )
    units = parameter_units(model.layout)
    lo, hi = np.full(x0.shape, -np.inf), np.full(x0.shape, np.inf)
    if bounds is not None:
        lo, hi = _check_bounds(model, bounds, mask, x0)
    scale = f_scale if f_scale is not None else 3 * (model.sigma or 1e-3 / 3)

    def run(mdl: ResidualModel, loss_: str, meth: str, cols_: NDArray[np.intp], base_x: Array):
        def fun(z: Array) -> Array:
            x = base_x.copy()
            x[cols_] = z
            return mdl.residuals(x)

        def jac(z: Array) -> Array:
            x = base_x.copy()
            x[cols_] = z
            return mdl.jacobian_columns(x, cols_)

        kw = {}
        if loss_ != "linear":
            kw = {"loss": loss_, "f_scale": scale}
        if meth == "trf":
            kw["bounds"] = (lo[cols_], hi[cols_])
        return scipy.optimize.least_squares(
            fun,
            base_x[cols_],
            jac=jac,
            method=meth,
            x_scale=units[cols_],
            max_nfev=max_nfev,
            ftol=tol,
            xtol=tol,
            gtol=tol,
            **kw,
        )

    fit_model = model
    outliers = np.zeros(0, dtype=np.intp)
    start = x0.copy()
    if loss != "linear":
        robust = run(model, loss, "trf", cols, x0)
        start[cols] = robust.x
        outliers = flag_outlier_poses(model, start, outlier_k)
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
            ident = _reanalysed(fit_model, x0, mask, rtol, ident)
            cols = np.flatnonzero(ident.identifiable)
            start = np.where(ident.identifiable, start, x0)
    sol = run(fit_model, "linear", method, cols, start)
    x = x0.copy()
    x[cols] = sol.x
    # "before": the nominal robot with the same frame/instrument parameters fitted to it
    reg = np.array(
        [
            ident.identifiable[k] and parameter_class(n) in ("instrument", "base")
            for k, n in enumerate(model.layout.names)
        ]
    )
    reg_cols = np.flatnonzero(reg)
    x_before = x0.copy()
    if reg_cols.size:
        x_before[reg_cols] = x[reg_cols]  # start from the calibrated robot's registration
        x_before[reg_cols] = run(fit_model, "linear", "trf", reg_cols, x_before).x
    r_before = fit_model.residuals(x_before)
    before = ResidualStats(
        float(np.sqrt(np.mean(r_before**2))),
        float(np.max(np.abs(r_before))),
        ResidualStats.of(model.residuals(x_before), model.row_pose, model.n_poses).per_pose_rms,
    )
    r_all = model.residuals(x)  # every pose, outliers included, for the report
    r = fit_model.residuals(x) if fit_model is not model else r_all
    jb = fit_model.jacobian_columns(x, cols)
    cov, std_cols, noise_dof, s, dof, ssr = _covariance(fit_model, x, jb, r, units[cols])
    std = np.full(x.shape, np.nan)
    std[cols] = std_cols
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std_cols, std_cols)
    names = model.layout.names
    pairs = tuple(
        (names[cols[i]], names[cols[j]], float(corr[i, j]))
        for i in range(cols.size)
        for j in range(i + 1, cols.size)
        if abs(corr[i, j]) > 0.9
    )
    o1 = float(np.exp(np.mean(np.log(s))) / np.sqrt(r.size)) if s.size else np.nan
    chi2 = None
    if model.sigma and dof > 0:
        # with shared errors the stated sigma is that of the underlying measurements (the
        # point coordinates) and the expected SSR/σ² is tr(P D Dᵀ), the effective dof
        chi2 = chi2_test(ssr, model.sigma, noise_dof)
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
        sigma_hat=float(np.sqrt(ssr / dof)) if dof > 0 else np.nan,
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
        tolerances=tol_si,
        change_checked=change_checked,
        registration=_registration_text(model, [names[k] for k in reg_cols]),
        quantity=QUANTITIES.get(model.name, "residual"),
        x_before=x_before,
    )


def _check_bounds(model, bounds, mask, x0) -> tuple[Array, Array]:
    try:
        lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    except (TypeError, ValueError):
        raise DataError(
            "bounds: expected (lower, upper), each a number or one per parameter"
        ) from None
    for name, b in (("lower", lo), ("upper", hi)):
        if b.shape not in ((), x0.shape):
            raise DataError(
                f"bounds: {name} bound must be a number or {x0.size} values (one per "
                f"parameter of the {model.name} model), got shape {b.shape}"
            )
    lo, hi = np.broadcast_to(lo, x0.shape).copy(), np.broadcast_to(hi, x0.shape).copy()
    bad = np.flatnonzero(mask & ~(lo < hi))  # also catches NaN
    if bad.size:
        raise DataError(
            f"bounds: {model.layout.names[bad[0]]} needs lower < upper, got "
            f"[{lo[bad[0]]}, {hi[bad[0]]}]"
        )
    outside = np.flatnonzero(mask & ((x0 < lo) | (x0 > hi)))
    if outside.size:
        raise DataError(
            f"bounds: the nominal value of {model.layout.names[outside[0]]} lies outside its bounds"
        )
    return lo, hi


def _reanalysed(
    fit_model: ResidualModel, x0: Array, mask: NDArray[np.bool_], rtol: float, old: Identifiability
) -> Identifiability:
    """The identifiability of what remains after the outlier poses were removed; what only
    the flagged poses excited is now fixed, with that reason."""
    new = analyse_identifiability(
        fit_model.structural_jacobian(x0), fit_model.layout, mask, rtol=rtol
    )
    lost = set(fit_model.layout.names_where(old.identifiable & ~new.identifiable))
    if not lost:
        return new
    why = "only the poses flagged as outliers determined it"
    fixed = tuple(replace(f, reason=why) if f.name in lost else f for f in new.fixed)
    return replace(new, fixed=fixed)


def _covariance(fit_model, x, jb, r, units_cols):
    """Covariance of the base set, its stds, the noise dof, the scaled singular values,
    the dof and the SSR."""
    dof = r.size - jb.shape[1]
    ssr = float(r @ r)
    sigma_hat2 = ssr / dof if dof > 0 else np.nan
    # (JᵀJ)⁻¹ through the SVD of the scaled Jacobian for conditioning
    js = jb * units_cols
    u_svd, s, vt = np.linalg.svd(js, full_matrices=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_scaled = (vt.T / s**2) @ vt
    cov = sigma_hat2 * inv_scaled * np.outer(units_cols, units_cols)
    noise_dof = float(dof)
    noise = fit_model.noise_map(x)
    if noise is not None and dof > 0:
        # Residuals that share measurement errors (r ≈ D ε, ε iid with variance σ_ε²): the
        # sandwich covariance (JᵀJ)⁻¹ Jᵀ D Dᵀ J (JᵀJ)⁻¹ σ_ε², with σ_ε² from
        # E[SSR] = σ_ε² tr(P D Dᵀ), P the projector off the columns of J.
        dt_u = (noise.T @ u_svd).T  # Uᵀ D, (r, q)
        noise_dof = float(noise.multiply(noise).sum() - np.sum(dt_u**2))
        with np.errstate(divide="ignore", invalid="ignore"):
            a_scaled = (vt.T / s) @ dt_u  # (JᵀJ)⁻¹ Jᵀ D in scaled parameters
        cov = (ssr / noise_dof) * (a_scaled @ a_scaled.T) * np.outer(units_cols, units_cols)
    std = np.sqrt(np.clip(np.diag(cov), 0, None)) if cov.size else np.zeros(0)
    return cov, std, noise_dof, s, dof, ssr
