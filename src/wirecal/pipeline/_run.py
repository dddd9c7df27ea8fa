"""One calibration: dataset + robot + measurement system + options -> result + validation.

The steps, in order (each raises a :mod:`wirecal._errors` exception on bad input, so a
caller that writes files writes nothing when one fails):

1. repeated readings of one point id averaged (``repeats='average'``) or kept;
2. the rows marked ``validation`` set aside (unmarked rows calibrate);
3. points for the point models: measured, or located from the readings through the rig;
4. the noise model and the weighting it gives the model kind (:mod:`._weighting`);
5. the residual model (:func:`wirecal.identification.build_model`), the free/fix patterns
   and tolerances checked against its parameter names;
6. the solve (:func:`wirecal.identification.calibrate`);
7. validation on the validation rows (:mod:`._validation`), the plausibility of the
   result and the refusal: why it must not be written as a calibrated robot ('' if it may).
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError, ModelError
from wirecal.geometry import fit_rigid_transform, pose_from_transform
from wirecal.identification import (
    CalibrationResult,
    ModelKind,
    Plausibility,
    build_model,
    calibrate,
    expand_tolerances,
    model_kind,
)
from wirecal.identification._pairs_normal import pair_sums_note
from wirecal.kinematics import JOINT_TERMS, RobotModel, edge_unit, tcp_positions
from wirecal.measurement import Dataset, PointSystem, WireRig, locate
from wirecal.pipeline._folds import extrapolation_notes
from wirecal.pipeline._options import CalibrationOptions, OptionError
from wirecal.pipeline._pose_validation import pose_arguments
from wirecal.pipeline._selection import apply_terms
from wirecal.pipeline._validation import validation_block
from wirecal.pipeline._weighting import NoiseModel, Weighting, noise_model, weighting_for

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CalibrationRun:
    """The outcome of :func:`run_calibration` (SI units).

    Attributes
    ----------
    result : CalibrationResult
    validation : dict or None
        Errors before/after on the validation rows (the result file's ``validation``
        block; keys ending in ``_m`` in metres), None without validation rows.
    plausibility : Plausibility
    refusal : str
        '' when the result may be written as a calibrated robot, else the reason.
    options : CalibrationOptions
    calibration_rows : ndarray of int
        File line of each calibration pose (after averaging: its first row).
    n_unlocated : int
        Calibration poses left out because their readings located no point.
    noise : NoiseModel
    weighting : Weighting
    notes : tuple of str
    selection : TermSelection or None
        The cross-validated choice of joint error terms (``options.terms == "auto"``).
    """

    result: CalibrationResult
    validation: dict[str, Any] | None
    plausibility: Plausibility
    refusal: str
    options: CalibrationOptions
    calibration_rows: NDArray[np.int64]
    n_unlocated: int = 0
    noise: NoiseModel = field(default_factory=NoiseModel)
    weighting: Weighting = field(default_factory=Weighting)
    notes: tuple[str, ...] = ()
    selection: Any = None

    @property
    def ok(self) -> bool:
        """The result may be written as a calibrated robot."""
        return not self.refusal

    def parameters(self) -> list[dict[str, Any]]:
        """Identified parameters: name, nominal, value, std (SI: m, rad, 1)."""
        r = self.result
        ident = r.identifiability
        return [
            {
                "name": r.layout.names[k],
                "nominal": float(r.model.x0[k]),
                "value": float(r.x[k]),
                "std": float(r.std[k]),
            }
            for k in np.flatnonzero(ident.identifiable)
        ]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary in SI (metres, radians); ``parameters_mm_deg`` repeats the
        parameters in mm and deg for reading."""
        r = self.result
        params = self.parameters()
        view = []
        for p in params:
            f = edge_unit(p["name"])[1]  # mm, deg, or 1 for a scale
            view.append({k: (v * f if k != "name" else v) for k, v in p.items()})
        return {
            "model": r.model.name,
            "success": bool(r.success),
            "n_poses": int(r.model.n_poses),
            "n_residuals": int(r.model.n_residuals),
            "rank": int(r.identifiability.rank),
            "residual_rms_before_m": float(r.before.rms),
            "residual_rms_after_m": float(r.after.rms),
            "parameters": params,
            "parameters_mm_deg": view,
            "validation_stats_mm": None if self.validation is None else self.validation["stats"],
            "plausibility": {
                "ok": bool(self.plausibility.ok),
                "summary": self.plausibility.summary,
            },
            "refusal": self.refusal,
            "n_unlocated": self.n_unlocated,
            "noise": self.noise.to_dict(),
            "weighting": self.weighting.description(),
            "notes": list(self.notes),
            "options": self.options.to_dict(),
            "term_selection": None if self.selection is None else self.selection.to_dict(),
        }

    def __repr__(self) -> str:
        r = self.result
        lines = [
            f"CalibrationRun({r.model.name} model, {r.model.n_poses} poses, rank "
            f"{r.identifiability.rank}, {'converged' if r.success else 'NOT converged'}; "
            f"{self.weighting.description()})",
            f"  residual RMS before {r.before.rms * 1e3:.4f} mm, after {r.after.rms * 1e3:.4f} mm",
        ]
        if self.validation is not None:
            for key, b in self.validation["stats"].items():
                if key.endswith("_before") and "rms_mm" in b:
                    a = self.validation["stats"].get(key.replace("_before", "_after"), {})
                    lines.append(
                        f"  validation {key.removesuffix('_before')} RMS before "
                        f"{b['rms_mm']:.4f} mm, after {a.get('rms_mm', float('nan')):.4f} mm"
                    )
        shown = self.to_dict()["parameters_mm_deg"]
        for p in shown[:8]:
            lines.append(f"  {p['name']:<12} {p['value']:+.5g} ± {p['std']:.3g}  (mm, deg)")
        if len(shown) > 8:
            lines.append(f"  … {len(shown) - 8} more parameters")
        lines.append(f"  plausibility: {self.plausibility.summary}")
        if self.refusal:
            lines.append(f"  refused as a calibrated robot: {self.refusal}")
        return "\n".join(lines)


#: The calibrated robot must do better on the held-out rows than the nominal one: an RMS
#: after above this factor of the RMS before (registered alike) refuses the result.
VALIDATION_WORSE_FACTOR = 1.05
_VALIDATION_FLOOR = 1e-6  # [m] below this both are at the noise floor of a perfect model


def _validation_worse(validation: dict | None) -> str:
    """The refusal when the calibrated robot is worse than the nominal one on the
    validation rows ('' when not, or when there are none)."""
    if not validation:
        return ""
    before = np.asarray(validation.get("per_pose_before_m", ()), dtype=float)
    after = np.asarray(validation.get("per_pose_after_m", ()), dtype=float)
    ok = np.isfinite(before) & np.isfinite(after)
    if before.shape != after.shape or not np.any(ok):
        return ""
    rms_b = float(np.sqrt(np.mean(before[ok] ** 2)))
    rms_a = float(np.sqrt(np.mean(after[ok] ** 2)))
    if rms_a <= VALIDATION_WORSE_FACTOR * rms_b + _VALIDATION_FLOOR:
        return ""
    what = str(validation.get("quantity", "error"))
    return (
        f"on the {int(ok.sum())} validation poses the {what} grew with the calibration "
        f"(RMS {rms_b * 1e3:.4g} -> {rms_a * 1e3:.4g} mm): gross errors in the calibration "
        "rows (see the outlier poses; a robust loss such as soft_l1 down-weights them), or a "
        "model the data do not fit"
    )


def refusal_reason(
    result: CalibrationResult, plaus: Plausibility, validation: dict | None = None
) -> str:
    """Why the result must not be used as a calibrated robot ('' when it may): the solve did
    not converge, a standard deviation or an unexplained change exceeds its tolerance, or
    the calibrated robot is worse than the nominal one on the validation rows."""
    if not result.success:
        return f"the solver did not converge ({result.message})"
    std = plaus.std_flags
    if std:
        names = ", ".join(f.name for f in std[:4]) + (" …" if len(std) > 4 else "")
        return (
            f"{len(std)} standard deviation(s) exceed their tolerance ({names}): the data "
            "do not determine them; fix them or measure more varied poses"
        )
    # a term of impossible sign (a joint deflecting against gravity) absorbs another error
    # and would correct a heavier payload the wrong way
    sign = [f for f in plaus.flags if f.kind == "sign"]
    if sign:
        names = ", ".join(f.name for f in sign[:4]) + (" …" if len(sign) > 4 else "")
        return (
            f"{len(sign)} term parameter(s) negative beyond 3 standard deviations ({names}): "
            "a joint does not deflect against its gravity torque; check the link masses and "
            "the payload, or drop the term"
        )
    # a change beyond tolerance that no frame/tool trade explains (swapped or mirrored
    # columns, wrong robot model, gross errors) must not leave as a calibrated robot
    bad = [f for f in plaus.flags if f.kind == "change" and f.cause != "frame/tool trade"]
    if bad:
        names = ", ".join(f.name for f in bad[:4]) + (" …" if len(bad) > 4 else "")
        return (
            f"{len(bad)} parameter change(s) exceed their tolerance ({names}; cause: "
            f"{bad[0].cause}): check the column mapping, units and robot model"
        )
    return _validation_worse(validation)


def _located(rig: WireRig, part: Dataset, unlocated: str) -> tuple[Any, NDArray[np.bool_]]:
    assert part.readings is not None  # _points checked
    loc = locate(rig, part.readings)
    bad = np.flatnonzero(~loc.ok)
    if bad.size and unlocated == "refuse":
        where = f"{part.file}: " if part.file else ""
        raise DataError(
            f"{where}row {part.rows[bad[0]]}: {bad.size} pose(s) could not be located from the "
            "wire readings (a position/distance model needs a located point per pose; "
            "the wire model takes incomplete readings)"
        )
    return loc, loc.ok


def _names_a_term(pattern: str) -> bool:
    """Whether ``pattern``'s last field matches a registered joint term's parameter."""
    field = pattern.rsplit(".", 1)[-1]
    return any(
        fnmatch.fnmatchcase(suffix, field) and field not in ("*", "?")
        for term in JOINT_TERMS.values()
        for suffix in term.parameters
    )


def _check_patterns(layout, patterns: tuple[str, ...] | None, option: str) -> None:
    if patterns is None:
        return
    try:
        layout.select(list(patterns))
    except ModelError as exc:
        raise OptionError(
            option,
            f"{exc}; parameters are named like j1.a, j2.beta, tool.z, rig.x, w1.offset"
            + (
                " (joint error terms such as j2.scale exist once the robot file enables them: "
                "error_terms: {j2: [scale]})"
                if any(_names_a_term(p) for p in patterns)
                else ""
            ),
        ) from None


def _data_arg(data: Any) -> Dataset:
    if not isinstance(data, Dataset):
        raise DataError(f"data: expected a wirecal.measurement.Dataset, got {type(data).__name__}")
    return data


def _points(kind: ModelKind, part: Dataset, system, unlocated: str):
    """(points for the model, points in the base frame of located rows or None, kept rows)."""
    if part.points is not None:
        return part.points, None, np.ones(part.n_rows, dtype=bool)
    if part.readings is None or not isinstance(system, WireRig):
        return None, None, np.ones(part.n_rows, dtype=bool)
    loc, ok = _located(system, part, unlocated)
    # the position model takes rig-frame points and identifies rig2base; distances are
    # frame-free and take the base-frame points their covariance is computed in
    pts = loc.points_in_rig if kind.sees_frame else loc.points
    return pts[ok], loc.points[ok], ok


_FRAME = ("rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz")


def _frame_identified(opts: CalibrationOptions) -> bool:
    """Whether every parameter of the measurement frame (``rig.*``) is free in a fit with
    these options: the base nominal, no fix pattern naming one, a free list (if any)
    naming all."""
    if opts.base != "nominal":
        return False

    def named(patterns: tuple[str, ...] | None, name: str) -> bool:
        return any(fnmatch.fnmatchcase(name, p) for p in patterns or ())

    if any(named(opts.fix, n) for n in _FRAME):
        return False
    return opts.tcp_only or opts.free is None or all(named(opts.free, n) for n in _FRAME)


def point_system_of(robot: RobotModel, data: Dataset, *, register: bool = True) -> PointSystem:
    """The point system of measured points given without one: named after the data, no
    stated noise, its placement (the start of the identified frame ``rig.*``) the rigid
    transform that best takes the points onto the nominal robot's TCPs, so a tracker
    standing anywhere converges like one in the base frame (``register=False``: the data's
    own frame, the base frame)."""
    assert data.points is not None
    name = Path(data.file).stem if data.file else "points"
    placement = np.zeros(6)
    if not register:
        return PointSystem(name, tuple(placement.tolist()), prefix="rig")
    try:
        fit = fit_rigid_transform(data.points, tcp_positions(robot, data.q))
        placement = pose_from_transform(fit.A2B)
    except DataError:  # fewer than 3 points, all on a line: the base frame
        pass
    return PointSystem(name, tuple(placement.tolist()), prefix="rig")


def run_calibration(
    robot: RobotModel,
    data: Dataset,
    system: Any = None,
    options: CalibrationOptions | None = None,
) -> CalibrationRun:
    """Identify ``robot`` from ``data`` measured with ``system`` (module docstring).

    Parameters
    ----------
    robot : RobotModel
        The nominal robot (its tool is the start value of ``tool.*``).
    data : Dataset
        Axis values with measured points and/or wire readings (SI), as read by
        :func:`wirecal.io.read_measurements` or simulated by :mod:`wirecal.simulation`.
    system : MeasurementSystem or None
        The measurement system the data come from: a wire rig (a point model locates its
        readings, a reading model evaluates it), a ball-bar (reading models), a point
        system such as a laser tracker (:class:`~wirecal.measurement.PointSystem`: the
        ``position`` model starts the frame at its placement, its noise weights the fit).
        ``None`` with measured points: a point system of the data (no stated noise).
    options : CalibrationOptions, optional
        Defaults: :class:`CalibrationOptions` ().
    """
    opts = CalibrationOptions() if options is None else options
    if not isinstance(opts, CalibrationOptions):
        raise DataError(f"options: expected CalibrationOptions, got {type(opts).__name__}")
    if not isinstance(robot, RobotModel):
        raise DataError(f"robot: expected a RobotModel, got {type(robot).__name__}")
    ds = _data_arg(data)
    kind = model_kind(opts.model)
    if opts.tool is not None:
        robot = robot.replace(tool=opts.tool)
    robot, selection = apply_terms(robot, ds, system, opts)
    if opts.repeats == "average":
        ds = ds.averaged()
    cal, val = ds.calibration(), ds.validation()
    if cal.n_rows == 0:
        where = f"{ds.file}: " if ds.file else ""
        raise DataError(f"{where}no calibration rows (every row is marked 'validation')")
    notes: list[str] = []
    if system is None and cal.points is not None:
        # the frame registered from the data only where it is identified: a measured base
        # or a fixed frame keeps the data's own frame (the base frame) as given
        system = point_system_of(robot, cal, register=_frame_identified(opts))
    points, located, kept = (None, None, np.ones(cal.n_rows, dtype=bool))
    if kind.data == "poses":
        points = cal.points
    if kind.locates:
        points, located, kept = _points(kind, cal, system, opts.unlocated)
        n_dropped = int(np.sum(~kept))
        if n_dropped:
            notes.append(f"{n_dropped} calibration pose(s) not located: left out")
            if kept.sum() < 10:
                raise DataError(f"only {int(kept.sum())} calibration rows could be located")
    q = cal.q[kept]
    counts = cal.counts[kept] if opts.repeats == "average" else np.ones(int(kept.sum()), np.int64)
    measured_points = points is not None and located is None
    noise = noise_model(
        opts.sigma, opts.repeatability, system, "points" if measured_points else "readings"
    )
    weighting = weighting_for(kind, opts.weighting, noise, system, counts, located)
    plain = weighting.note.startswith("iid")  # equal weights are the right ones there
    if weighting.note and opts.weighting != "none" and not weighting.weighted and not plain:
        if noise.known:
            notes.append(f"not weighted: {weighting.note}")
    poses = pose_arguments(kind, cal, kept, counts, opts)  # orientations of a 6-DoF probe
    slow = pair_sums_note(kind.name, q.shape[0])  # distance-all without its compiled kernel
    if slow:
        notes.append(slow)
    res_model = build_model(
        kind.name,
        robot,
        q,
        points=points,
        readings=None if kind.locates else cal.readings,
        rig=system,
        base=opts.base,
        covariates={k: v[kept] for k, v in cal.covariates.items()},
        **weighting.kwargs,
        **poses,
    )
    _check_patterns(res_model.layout, opts.free, "free")
    _check_patterns(res_model.layout, opts.fix, "fix")
    tolerances = None
    if opts.tolerances is not None:
        try:
            tolerances = expand_tolerances(
                res_model.layout.names,
                opts.tolerances,
                length_factor=opts.length_factor,
                angle_factor=opts.angle_factor,
            )
        except DataError as exc:
            raise OptionError("tolerances", str(exc).removeprefix("tolerances: ")) from None
    result = calibrate(
        res_model,
        free=list(opts.free) if opts.free else None,
        fix=list(opts.fix) if opts.fix else None,
        tcp_only=opts.tcp_only,
        tolerances=tolerances,
        method=opts.method,
        loss=opts.loss,
        max_nfev=opts.max_nfev,
    )
    validation = None
    if opts.validate and val.n_rows:
        val_points = None
        if kind.locates:
            val_points, _, _ = _points(kind, val, system, "refuse")
        elif poses:
            val_points = val.points
        validation = validation_block(kind, result, val, val_points, system)
    if val.n_rows:
        notes += extrapolation_notes(robot.axis_names, robot.revolute_axes, q, val.q)
    plaus = result.plausibility()
    return CalibrationRun(
        result=result,
        validation=validation,
        plausibility=plaus,
        refusal=refusal_reason(result, plaus, validation),
        options=opts,
        calibration_rows=cal.rows[kept],
        n_unlocated=int(np.sum(~kept)),
        noise=noise,
        weighting=weighting,
        notes=tuple(notes),
        selection=selection,
    )
