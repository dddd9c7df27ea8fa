"""The identification solve: free set, identifiability, least squares, robust refit with
outlier flags, covariance, χ² and the :class:`CalibrationResult`.

Front door in the manner of ``least_squares``: options are strings checked up front
(``_checks``); non-convergence is a field of the result, not an exception. The steps live
in their own modules: ``_checks`` and ``_bounds`` (arguments), ``_fit`` (one least-squares
run), ``_outliers`` (robust flags, identifiability after them), ``_covariance`` and
``_chi2`` (uncertainty and the noise test).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._blocks import gram_equivalent
from wirecal.identification._bounds import parameter_bounds
from wirecal.identification._checks import LOSSES, METHODS, check_model, check_options, free_mask
from wirecal.identification._chi2 import fit_chi2
from wirecal.identification._covariance import fit_covariance, strong_correlations
from wirecal.identification._fit import FitSettings, fit_columns
from wirecal.identification._identifiability import (
    Identifiability,
    analyse_identifiability,
    parameter_class,
    parameter_units,
    structural_point,
)
from wirecal.identification._models import ResidualModel
from wirecal.identification._outliers import check_robust_size, flag_outlier_poses, reanalysed
from wirecal.identification._plausibility import resolve_tolerances
from wirecal.identification._result import (
    QUANTITIES,
    CalibrationResult,
    ResidualStats,
    pair_fit_statistics,
)

__all__ = ["LOSSES", "METHODS", "calibrate", "flag_outlier_poses", "free_mask"]

Array = NDArray[np.float64]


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
    model = check_model(model)
    check_options(
        method=method,
        loss=loss,
        bounds=bounds,
        f_scale=f_scale,
        max_nfev=max_nfev,
        outlier_k=outlier_k,
        tol=tol,
        rtol=rtol,
    )
    mask = free_mask(model, free, fix, tcp_only=tcp_only)
    tol_si, change_checked = resolve_tolerances(
        model.layout,
        model.n_robot,
        dict(getattr(model.robot, "tolerances", ()) or ()),
        tolerances,
        base_measured=model.base == "measured",
    )
    x0 = model.x0.copy()
    xs = structural_point(model.layout, x0)
    gram = getattr(model, "gram_factor", None)  # all pairs: from blocks of rows
    jac = gram(xs, mask) if gram is not None else None
    if jac is None:
        jac = gram_equivalent(model.structural_jacobian(xs), mask)
    ident = analyse_identifiability(jac, model.layout, mask, rtol=rtol)
    del jac
    _check_enough(model, model.n_residuals, np.flatnonzero(ident.identifiable).size)
    lo, hi = parameter_bounds(model, bounds, mask, x0)
    settings = FitSettings(
        x_scale=parameter_units(model.layout),
        lower=lo,
        upper=hi,
        f_scale=f_scale if f_scale is not None else 3 * (model.sigma or 1e-3 / 3),
        max_nfev=max_nfev,
        tol=tol,
    )
    fit_model, ident, outliers, start = model, ident, np.zeros(0, dtype=np.intp), x0
    if loss != "linear":
        check_robust_size(model, loss)
        fit_model, ident, outliers, start = _robust_stage(
            model, ident, mask, settings, loss, outlier_k, rtol
        )
    cols = np.flatnonzero(ident.identifiable)
    sol = fit_columns(fit_model, cols, start, settings, method=method)
    x = x0.copy()
    x[cols] = sol.x
    reg_cols = _registration_columns(model, ident)
    pairs, rows = None, None  # all pairs: statistics by passes over the pairs, no row list
    if getattr(fit_model, "has_normal_equations", False) and not reg_cols.size:
        x_before = x0.copy()
        before, after, r_all, rows, pairs = pair_fit_statistics(model, fit_model, x_before, x)
        r = r_all if fit_model is model else np.zeros(0)
    else:
        r = np.asarray(sol.fun, dtype=float)  # the final fit's rows at x
        r_all = r if fit_model is model else model.residuals(x)  # every pose, for the report
        x_before, before = _before(model, fit_model, x0, x, reg_cols, settings)
        # per-pose RMS over every row (flagged poses show their large residuals); RMS and
        # max over the rows the final fit used
        per_pose = ResidualStats.of_model(r_all, model).per_pose_rms
        after = ResidualStats(float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))), per_pose)
    fc = fit_covariance(
        fit_model, x, np.asarray(sol.jac), r, settings.x_scale[cols],
        getattr(sol, "noise_products", None), rows=rows,
    )  # fmt: skip
    n_rows = r.size if rows is None else rows[1]
    std = np.full(x.shape, np.nan)
    std[cols] = fc.std
    names = model.layout.names
    s = fc.singular_values
    return CalibrationResult(
        model=model,
        x=x,
        std=std,
        covariance=fc.covariance,
        identifiability=ident,
        before=before,
        after=after,
        residuals=r_all,
        sigma_hat=float(np.sqrt(fc.ssr / fc.dof)) if fc.dof > 0 else np.nan,
        dof=fc.dof,
        chi2=fit_chi2(model.sigma, fc.ssr, fc.dof, fc.noise_dof, fc.noise_dof2),
        correlations=strong_correlations(names, fc.covariance, fc.std, cols),
        observability_o1=float(np.exp(np.mean(np.log(s))) / np.sqrt(n_rows)) if s.size else np.nan,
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
        quantity=getattr(model, "quantity", None) or QUANTITIES.get(model.name, "residual"),
        x_before=x_before,
        ssr=fc.ssr,
        n_rows=int(n_rows),
        pair_residuals=pairs,
    )


def _check_enough(model: ResidualModel, m: int, n_cols: int, outliers: int = 0) -> None:
    if m > n_cols:
        return
    if outliers:
        raise DataError(
            f"{model.name} model: {outliers} of {model.n_poses} poses flagged as "
            f"outliers leave {m} residuals for {n_cols} "
            "identifiable parameters; raise outlier_k or measure more poses"
        )
    raise DataError(
        f"{model.name} model: {m} residuals for {n_cols} identifiable parameters; "
        "measure more poses"
    )


def _robust_stage(
    model: ResidualModel,
    ident: Identifiability,
    mask: NDArray[np.bool_],
    settings: FitSettings,
    loss: str,
    outlier_k: float,
    rtol: float,
) -> tuple[ResidualModel, Identifiability, NDArray[np.intp], Array]:
    """A robust fit (trf), the poses it flags, and the model, identifiability and start
    of the final fit on the data as if those poses had never been measured."""
    x0 = model.x0
    cols = np.flatnonzero(ident.identifiable)
    start = x0.copy()
    start[cols] = fit_columns(model, cols, x0, settings, loss=loss).x
    outliers = flag_outlier_poses(model, start, outlier_k)
    if not outliers.size:
        return model, ident, outliers, start
    drop = np.zeros(model.n_poses, dtype=bool)
    drop[outliers] = True
    fit_model = model.without_poses(drop)
    _check_enough(model, fit_model.n_residuals, cols.size, outliers.size)
    ident = reanalysed(fit_model, x0, mask, rtol, ident)
    return fit_model, ident, outliers, np.where(ident.identifiable, start, x0)


def _registration_columns(model: ResidualModel, ident: Identifiability) -> NDArray[np.intp]:
    """The base set's frame, base (when measured) and instrument parameters."""
    reg = [
        ident.identifiable[k] and parameter_class(n) in ("instrument", "base")
        for k, n in enumerate(model.layout.names)
    ]
    return np.flatnonzero(np.array(reg, dtype=bool))


def _before(
    model: ResidualModel,
    fit_model: ResidualModel,
    x0: Array,
    x: Array,
    reg_cols: NDArray[np.intp],
    settings: FitSettings,
) -> tuple[Array, ResidualStats]:
    """ "Before": the nominal robot with the same frame/instrument parameters fitted to it,
    started from the calibrated robot's registration; its residual statistics (RMS and max
    over the final fit's rows, per pose over every row)."""
    x_before = x0.copy()
    if reg_cols.size:
        x_before[reg_cols] = x[reg_cols]
        sol = fit_columns(fit_model, reg_cols, x_before, settings)
        x_before[reg_cols] = sol.x
        r_before = np.asarray(sol.fun, dtype=float)
    else:
        r_before = fit_model.residuals(x_before)
    r_every = r_before if fit_model is model else model.residuals(x_before)
    stats = ResidualStats(
        float(np.sqrt(np.mean(r_before**2))),
        float(np.max(np.abs(r_before))),
        ResidualStats.of_model(r_every, model).per_pose_rms,
    )
    return x_before, stats
