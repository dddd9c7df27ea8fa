"""Choosing the joint error terms of a calibration by k-fold cross-validation over poses.

The candidates are *families* of terms (a spec such as ``scale``, ``harmonics:1``,
``harmonics:2``, ``compliance``, ``thermal``, ``drift``), each enabled on every joint it
applies to. Forward selection, starting from the geometric model (no terms):

1. for every family not yet in the set, the set plus that family is calibrated k times,
   each time without one fold of the calibration poses (:func:`~._folds.make_folds`), and
   its error on the held-out poses is recorded (per pose: the validation error of
   :func:`~wirecal.pipeline.run_calibration`, e.g. the position error in mm);
2. an extension *qualifies* only if it **lowers the cross-validated error beyond its
   spread**: with ``d_f`` the per-fold RMS of the current set minus that of the extension
   on fold f, ``mean(d) > z · std(d) / sqrt(k)`` (z = 2 by default: the lowering is more
   than twice its standard error over the folds), the pooled RMS falls, it adds an
   identifiable parameter and its full fit is not refused. Among the qualifiers, the one
   with the fewest term parameters whose CV error is not above the lowest qualifier's by
   more than z standard errors of their paired per-fold difference becomes the current
   set (so ``harmonics:2`` must earn its second order against ``harmonics:1`` as
   ``harmonics:1`` earns its first);
3. repeat until no extension qualifies.

Before it is scored, a candidate's term parameters that its full fit (all calibration rows)
leaves weakly determined are fixed at nominal (:mod:`._selection_fix`): a plausibility flag
``std`` (standard deviation above its tolerance) or ``weak`` (in a weakly determined
direction of the identifiability analysis, its value within 3 standard deviations of
nominal) removes that term from the candidate on that joint (a harmonic order's sine and
cosine together, decided by the group's joint χ² test: a pair with one member well
determined stays), one group per refit, and the rest is fitted again; term parameters the
identifiability analysis does not identify are fixed the same way first. A lower CV error of a
parameter the data do not determine is not evidence for it; but the family's other joints
may well be (the wrist compliances of a UR10 carry little gravity torque, its shoulder and
elbow compliances a lot). If nothing of the family is left, it is not a candidate. The
candidate is then scored with the term parameters that are left, written per joint
(``j2:compliance,j3:compliance``) where any were fixed, and reported with the fixed ones and
their flags.

Every candidate's pooled CV RMS, the per-fold RMS and their spread (standard error of the
per-fold mean), the lowering against the set it extends with its standard error, the
number of identifiable parameters and AIC/BIC of the full fit (Gaussian with unknown σ:
``n ln(SSR/n) + 2p`` and ``+ p ln n``, n residuals, p = rank) are reported beside the
choice. A candidate whose full fit is refused (not converged, a standard deviation of a
parameter other than its terms beyond its tolerance) cannot be chosen, and neither can one
whose fit gives a term of physical sign the wrong one (a compliance below zero by more than
3 standard deviations, :data:`wirecal.identification.NONNEGATIVE_TERMS`): a lower CV error of that
set shows another error the term absorbs, not a compliance.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wirecal._errors import DataError, ModelError, WirecalError
from wirecal.kinematics import RobotModel, parse_term_spec
from wirecal.pipeline._folds import data_times, make_folds
from wirecal.pipeline._options import CalibrationOptions, OptionError
from wirecal.pipeline._selection_fix import (
    FixedParameter,
    fit_fixing_weak,
    sign_refusal,
    spec_of,
    with_term_names,
)

#: Default spread factor z of the rule (module docstring).
SPREAD_FACTOR = 2.0
_BASE_FAMILIES = ("scale", "harmonics:1", "harmonics:2", "compliance")


def term_spec_parameters(robot: RobotModel, spec: str) -> dict[str, float]:
    """``{parameter name: 0.0}`` of a term spec (``"scale,harmonics:2"``,
    :func:`wirecal.kinematics.parse_term_spec`); ``""``, ``"none"`` or ``"geometric"`` = no
    terms."""
    text = (spec or "").strip()
    if text in ("", "none", "geometric"):
        return {}
    return dict(parse_term_spec(robot, text))


def with_term_spec(robot: RobotModel, spec: str) -> RobotModel:
    """``robot`` with the terms of ``spec`` enabled (added to those it has, value 0)."""
    new = dict(robot.terms)
    for name, value in term_spec_parameters(robot, spec).items():
        new.setdefault(name, value)
    return dataclasses.replace(robot, terms=tuple(new.items()))


def _gravity_load_known(robot: RobotModel, cov) -> bool:
    """Whether gravity torques can be nonzero: link masses, a payload, or payload rows."""
    masses = [getattr(link, "mass", 0.0) or 0.0 for link in robot.links]
    payload = cov.get("payload") if hasattr(cov, "get") else None
    rows = payload is not None and bool(np.any(np.asarray(payload) > 0))
    return any(m > 0 for m in masses) or robot.payload > 0 or rows


def default_families(robot: RobotModel, data) -> tuple[str, ...]:
    """The families :func:`select_terms` tries: ``scale``, ``harmonics:1``,
    ``harmonics:2``; ``compliance`` when a gravity load is known (link masses, a payload or
    a payload column: without one the torques are zero); ``thermal`` with a temperature;
    ``drift`` with a time. Only families that apply to some joint of ``robot``."""
    cov = getattr(data, "covariates", None) or {}
    fams = [f for f in _BASE_FAMILIES if f != "compliance" or _gravity_load_known(robot, cov)]
    if "temperature" in cov:
        fams.append("thermal")
    if data_times(data) is not None:
        fams.append("drift")
    out = []
    for fam in fams:
        try:
            if term_spec_parameters(robot, fam):
                out.append(fam)
        except WirecalError:
            continue  # not registered, or applies to no joint of this robot
    return tuple(out)


@dataclass(frozen=True)
class CandidateScore:
    """One candidate term set's cross-validation (errors in m; ``spec`` '' = geometric).

    ``spec`` is the set actually scored (per joint where a term was fixed), ``family``
    the family that extended ``parent`` into it, ``parameters`` its term parameters and
    ``fixed`` those fixed at nominal because its full fit left them weakly determined.
    ``lowering`` and ``lowering_se`` compare it with the set it extends (``parent``);
    ``accepted`` says whether it became the current set. A family of which nothing is left
    once the weak parameters are fixed is not a candidate: ``scored`` is False, its CV
    numbers NaN.
    """

    spec: str
    parent: str | None
    n_terms: int
    n_identifiable: int
    cv_rms: float
    fold_rms: tuple[float, ...]
    cv_spread: float
    aic: float
    bic: float
    fit_rms: float
    refusal: str
    weak: tuple[str, ...] = ()
    lowering: float = math.nan
    lowering_se: float = math.nan
    accepted: bool = False
    family: str = ""
    parameters: tuple[str, ...] = ()
    fixed: tuple[FixedParameter, ...] = ()

    @property
    def scored(self) -> bool:
        return math.isfinite(self.cv_rms)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able, errors in mm."""
        mm = 1e3

        def num(v: float) -> float | None:
            return v * mm if math.isfinite(v) else None

        return {
            "terms": self.spec or "geometric",
            "family": self.family or None,
            "term_parameters": list(self.parameters),
            "fixed_at_nominal": [f.to_dict() for f in self.fixed],
            "scored": self.scored,
            "extends": None if self.parent is None else (self.parent or "geometric"),
            "n_term_parameters": self.n_terms,
            "n_identifiable": self.n_identifiable,
            "cv_rms_mm": num(self.cv_rms),
            "cv_fold_rms_mm": [v * mm for v in self.fold_rms],
            "cv_spread_mm": num(self.cv_spread),
            "lowering_mm": None if math.isnan(self.lowering) else self.lowering * mm,
            "lowering_se_mm": None if math.isnan(self.lowering_se) else self.lowering_se * mm,
            "aic": self.aic if math.isfinite(self.aic) else None,
            "bic": self.bic if math.isfinite(self.bic) else None,
            "fit_rms_mm": num(self.fit_rms),
            "refusal": self.refusal,
            "weakly_determined": list(self.weak),
            "accepted": self.accepted,
        }


@dataclass(frozen=True)
class TermSelection:
    """The outcome of :func:`select_terms`: every candidate and the chosen spec."""

    candidates: tuple[CandidateScore, ...]
    chosen: str
    k: int
    fold_order: str
    spread_factor: float
    quantity: str

    @property
    def rule(self) -> str:
        return (
            f"a term family is kept only if it lowers the {self.k}-fold cross-validated RMS "
            f"{self.quantity} by more than {self.spread_factor:g} standard errors of the "
            "per-fold lowering; its weakly determined term parameters are fixed at nominal "
            "and the rest scored"
        )

    @property
    def chosen_candidate(self) -> CandidateScore:
        """The accepted candidate the choice is (the geometric fit when no term was kept)."""
        return [c for c in self.candidates if c.accepted][-1]

    def to_dict(self) -> dict[str, Any]:
        best = self.chosen_candidate
        return {
            "chosen": self.chosen or "geometric",
            "chosen_parameters": list(best.parameters),
            "fixed_at_nominal": [f.to_dict() for f in best.fixed],
            "rule": self.rule,
            "folds": self.k,
            "fold_order": self.fold_order,
            "quantity": self.quantity,
            "units": {"errors": "mm", "aic_bic": "1", "fixed_at_nominal": "per entry"},
            "candidates": [c.to_dict() for c in self.candidates],
        }

    def table(self) -> str:
        """A text table of the candidates (mm), each with the per-joint set it scored and
        the term parameters fixed at nominal for it."""
        w = max([32, *(len(c.spec) for c in self.candidates)])
        lines = [
            f"term selection ({self.rule}):",
            f"  {'terms':<{w}} {'p':>3} {'CV RMS mm':>10} {'± spread':>9} {'lowering':>9} "
            f"{'± se':>7} {'AIC':>10} {'BIC':>10}",
        ]

        def num(v: float, fmt: str) -> str:
            return "" if math.isnan(v) else format(v, fmt)

        for c in self.candidates:
            mark = " <- chosen" if (c.spec == self.chosen and c.accepted) else ""
            mark += f" (refused: {c.refusal})" if c.refusal and c.scored else ""
            mark += f" ({c.refusal})" if not c.scored else ""
            if c.weak and not c.refusal:
                more = " …" if len(c.weak) > 3 else ""
                mark += f" (weakly determined: {', '.join(c.weak[:3])}{more})"
            if c.fixed:
                fixed = ", ".join(f"{f.name} {f.flag}" for f in c.fixed)
                mark += f" (fixed at nominal: {fixed})"
            lines.append(
                f"  {c.spec or 'geometric':<{w}} {c.n_identifiable:>3} "
                f"{num(c.cv_rms * 1e3, '.4f'):>10} {num(c.cv_spread * 1e3, '.4f'):>9} "
                f"{num(c.lowering * 1e3, '+.4f'):>9} {num(c.lowering_se * 1e3, '.4f'):>7} "
                f"{num(c.aic, '.1f'):>10} {num(c.bic, '.1f'):>10}" + mark
            )
        return "\n".join(lines)


def _held_out(robot, cal, folds, f, system, opts) -> np.ndarray:
    from wirecal.pipeline._run import run_calibration

    part = cal.with_split(np.where(folds == f, "validation", "calibration"))
    run = run_calibration(robot, part, system, opts)
    if run.validation is None:
        raise DataError("cross-validation: the model gives no validation error")
    return np.asarray(run.validation["per_pose_after_m"], dtype=float)


_NOTHING_LEFT = (
    "not a candidate: every term parameter it adds is weakly determined (fixed at nominal)"
)


def _score(robot, names, family, parent, cal, folds, k, system, opts) -> CandidateScore:
    """The candidate of term parameters ``names`` (beside the robot's own), its weakly
    determined ones fixed at nominal first (module docstring); ``parent`` the candidate
    it extends (None for the geometric fit)."""
    from wirecal.pipeline._run import run_calibration

    full_opts = dataclasses.replace(opts, validate=False)
    full, kept, fixed = fit_fixing_weak(
        robot, names, lambda m: run_calibration(m, cal, system, full_opts)
    )
    if parent is not None:  # what the set it extends fixed stays fixed (and is reported)
        fixed = (*parent.fixed, *fixed)
    r = full.result
    res = np.asarray(r.residuals, dtype=float)  # empty for all pairs above 1,000 poses
    n, p = (
        (res.size, int(r.identifiability.rank)) if res.size else (r.n_rows, r.identifiability.rank)
    )
    ssr = max(float(res @ res) if res.size else r.ssr, 1e-300)
    loglik = n * math.log(ssr / n)
    score = CandidateScore(
        spec=spec_of(robot, kept),
        parent=None if parent is None else parent.spec,
        n_terms=len(kept),
        n_identifiable=p,
        cv_rms=math.nan,
        fold_rms=(),
        cv_spread=math.nan,
        aic=loglik + 2 * p,
        bic=loglik + p * math.log(n),
        fit_rms=float(r.after.rms),
        refusal=full.refusal or sign_refusal(full.plausibility, kept),
        family=family,
        parameters=kept,
        fixed=fixed,
    )
    if parent is not None and not set(kept) - set(parent.parameters):
        return dataclasses.replace(score, refusal=_NOTHING_LEFT)
    model = with_term_names(robot, kept)
    errors = [_held_out(model, cal, folds, f, system, opts) for f in range(k)]
    fold_rms = tuple(float(np.sqrt(np.nanmean(e**2))) for e in errors)
    pooled = float(np.sqrt(np.nanmean(np.concatenate(errors) ** 2)))
    score = dataclasses.replace(
        score,
        cv_rms=pooled,
        fold_rms=fold_rms,
        cv_spread=float(np.std(fold_rms, ddof=1) / math.sqrt(k)),
    )
    if parent is None:
        return score
    d = np.asarray(parent.fold_rms) - np.asarray(fold_rms)
    return dataclasses.replace(
        score, lowering=float(d.mean()), lowering_se=float(d.std(ddof=1) / math.sqrt(k))
    )


def _qualifies(s: CandidateScore, current: CandidateScore, z: float) -> bool:
    # an extension that adds no identifiable parameter (e.g. compliance without any gravity
    # load) changes the fit only by round-off: never a reason to keep it
    return (
        s.scored
        and not s.refusal
        and not s.weak
        and s.n_identifiable > current.n_identifiable
        and s.cv_rms < current.cv_rms
        and s.lowering > z * s.lowering_se
    )


def _pick(trials, current: CandidateScore, z: float, k: int):
    """``(family, score, accepted)`` of one step: among the extensions that qualify, the
    one of fewest parameters whose CV error is not above the lowest one's beyond the spread
    of their paired per-fold difference (a larger set must earn its parameters against a
    smaller one as against the current set); without a qualifier the lowest CV error,
    not accepted."""
    scored = [t for t in trials if t[1].scored] or list(trials)
    best_fam, best = min(scored, key=lambda t: t[1].cv_rms if t[1].scored else math.inf)
    good = [(f, s) for f, s in trials if _qualifies(s, current, z)]
    if not good:
        return best_fam, best, False
    low_fam, low = min(good, key=lambda t: t[1].cv_rms)
    for fam, s in sorted(good, key=lambda t: (t[1].n_terms, t[1].cv_rms)):
        d = np.asarray(s.fold_rms) - np.asarray(low.fold_rms)
        if s is low or d.mean() <= z * d.std(ddof=1) / math.sqrt(k):
            return fam, s, True
    return low_fam, low, True  # pragma: no cover - the lowest one always returns above


def select_terms(
    robot: RobotModel,
    data,
    system: Any = None,
    options: CalibrationOptions | None = None,
    *,
    families: Sequence[str] | None = None,
    k: int = 5,
    fold_order: str = "auto",
    seed: int = 0,
    spread_factor: float = SPREAD_FACTOR,
) -> TermSelection:
    """Choose the joint error terms of ``robot`` for ``data`` (module docstring).

    Parameters are those of :func:`~wirecal.pipeline.run_calibration` (its ``options.terms``
    is ignored here), plus the term ``families`` to try (default
    :func:`default_families`), the number of folds ``k``, ``fold_order`` and ``seed`` of
    :func:`~._folds.make_folds`, and the rule's ``spread_factor`` z. Only the calibration
    rows of ``data`` take part (its validation rows stay unseen). The robot's own terms stay
    in every candidate; the families add to them.
    """
    opts = CalibrationOptions() if options is None else options
    if not isinstance(opts, CalibrationOptions):
        raise DataError(f"options: expected CalibrationOptions, got {type(opts).__name__}")
    if not (isinstance(spread_factor, int | float) and spread_factor >= 0):
        raise DataError(f"spread_factor: expected a number >= 0, got {spread_factor!r}")
    opts = dataclasses.replace(opts, terms=None, validate=True)
    ds = data.averaged() if opts.repeats == "average" else data
    cal = ds.calibration()
    fams = tuple(default_families(robot, cal) if families is None else families)
    for fam in fams:
        if not isinstance(fam, str) or not term_spec_parameters(robot, fam):
            raise DataError(f"families: {fam!r} enables no term on robot {robot.name!r}")
    folds = make_folds(cal, k, order=fold_order, seed=seed)
    order = (
        "time"
        if fold_order == "time" or (fold_order == "auto" and data_times(cal) is not None)
        else "shuffled"
    )
    current = _score(robot, (), "", None, cal, folds, k, system, opts)
    current = dataclasses.replace(current, accepted=True)
    scores = [current]
    remaining = list(fams)
    while remaining:
        trials = []
        for fam in remaining:
            names = (*current.parameters, *term_spec_parameters(robot, fam))
            s = _score(robot, names, fam, current, cal, folds, k, system, opts)
            trials.append((fam, s))
        best_fam, best, ok = _pick(trials, current, spread_factor, k)
        scores.extend(
            dataclasses.replace(s, accepted=True) if (ok and s is best) else s for _, s in trials
        )
        if not ok:
            break
        current = dataclasses.replace(best, accepted=True)
        remaining.remove(best_fam)
        # a family that a chosen one contains adds nothing (harmonics:1 after harmonics:2)
        have = set(current.parameters) | {f.name for f in current.fixed}
        remaining = [f for f in remaining if set(term_spec_parameters(robot, f)) - have]
    quantity = "position error" if cal.points is not None else "reading error"
    return TermSelection(
        candidates=tuple(scores),
        chosen=current.spec,
        k=k,
        fold_order=order,
        spread_factor=float(spread_factor),
        quantity=quantity,
    )


def apply_terms(robot: RobotModel, data, system: Any, opts: CalibrationOptions):
    """``(robot with the terms of opts.terms, the TermSelection or None)``: ``"auto"``
    selects them (:func:`select_terms`), a spec enables them."""
    if opts.terms is None:
        return robot, None
    if opts.terms == "auto":
        sel = select_terms(robot, data, system, opts)
        return with_term_spec(robot, sel.chosen), sel
    try:
        model = with_term_spec(robot, opts.terms)
    except ModelError as exc:
        raise OptionError("terms", str(exc).removeprefix("terms: ")) from None
    _check_term_inputs(robot, data, set(term_spec_parameters(robot, opts.terms)))
    return model, None


def _check_term_inputs(robot: RobotModel, data, names: set[str]) -> None:
    """Refuse terms the data cannot drive: without their covariate a term's effect is zero,
    its parameters would be "fixed at nominal" and written as if identified."""
    cov = getattr(data, "covariates", None) or {}
    needs = (
        ("thermal", "temperature" in cov, "a per-row temperature (a temperature_C column)"),
        ("drift", data_times(data) is not None, "a per-row time (a time_s column)"),
        (
            "compliance",
            _gravity_load_known(robot, cov),
            "a gravity load: link masses in the robot file, its payload, or a per-row "
            "payload (a payload_kg column) above 0",
        ),
    )
    for term, have, what in needs:
        if not have and any(n.rsplit(".", 1)[-1] == term for n in names):
            raise OptionError("terms", f"the {term} term needs {what}; the data have none")


__all__ = [
    "SPREAD_FACTOR",
    "CandidateScore",
    "TermSelection",
    "apply_terms",
    "default_families",
    "select_terms",
    "term_spec_parameters",
    "with_term_spec",
]
