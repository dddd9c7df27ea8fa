"""The calibration run behind :func:`wirecal.api.calibrate`.

Until :mod:`wirecal.pipeline` exists this module runs the library steps the ``calibrate``
command runs (average repeats, locate for point models, build the residual model, solve,
plausibility, validation on the rows marked ``validation``) and returns an object with the
attributes of ``pipeline.CalibrationRun``: ``result``, ``validation``, ``plausibility``,
``refusal`` and ``to_dict()``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wirecal._errors import DataError, ModelError

POINT_MODELS = ("position", "distance", "distance-all")
OPTION_DEFAULTS: dict[str, Any] = {
    "model": "position",
    "free": None,
    "fix": None,
    "base": "nominal",
    "tcp_only": False,
    "tolerances": None,
    "weighting": "auto",
    "sigma": None,
    "loss": "linear",
    "method": "trf",
    "max_nfev": None,
    "repeats": "average",
}


@dataclass(frozen=True)
class Run:
    """The outcome of one calibration (SI), as ``pipeline.CalibrationRun``."""

    result: Any
    validation: dict | None
    plausibility: Any
    refusal: str
    options: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"options": dict(self.options), "refusal": self.refusal}


def refusal_of(result: Any, plaus: Any) -> str:
    """Why the result must not be used as a calibrated robot ('' when it may)."""
    if not result.success:
        return f"the solver did not converge ({result.message})"
    std = plaus.std_flags
    if std:
        names = ", ".join(f.name for f in std[:4]) + (" …" if len(std) > 4 else "")
        return (
            f"{len(std)} standard deviation(s) exceed their tolerance ({names}): the data "
            "do not determine them; fix them or measure more varied poses"
        )
    bad = [f for f in plaus.flags if f.kind == "change" and f.cause != "frame/tool trade"]
    if bad:
        names = ", ".join(f.name for f in bad[:4]) + (" …" if len(bad) > 4 else "")
        return (
            f"{len(bad)} parameter change(s) exceed their tolerance ({names}; cause: "
            f"{bad[0].cause}): check the column mapping, units and robot model"
        )
    return ""


def _points(part: Any, rig: Any, kind: str) -> Any:
    from wirecal.measurement import locate

    if part.points is not None:
        return part.points
    if part.readings is None or rig is None or kind not in POINT_MODELS:
        return None
    loc = locate(rig, part.readings)
    bad = np.flatnonzero(~loc.ok)
    if bad.size:
        raise DataError(
            f"{part.file or 'data'}: line {part.rows[bad[0]]}: {bad.size} pose(s) could not "
            "be located from the wire readings (a position/distance model needs a located "
            "point per pose; the wire model takes incomplete readings)"
        )
    return loc.points_in_rig


def run(robot: Any, data: Any, system: Any, options: dict) -> Run:
    """Calibrate ``robot`` on the calibration rows of ``data`` (see the module text)."""
    from wirecal.identification import build_model
    from wirecal.identification import calibrate as identify

    kind = options["model"]
    ds = data.averaged() if options["repeats"] == "average" else data
    cal, val = ds.calibration(), ds.validation()
    if cal.n_rows == 0:
        raise DataError(f"{data.file or 'data'}: no calibration rows (every row is 'validation')")
    model = build_model(
        kind,
        robot,
        cal.q,
        points=_points(cal, system, kind),
        readings=cal.readings,
        rig=system,
        sigma=options["sigma"],
        base=options["base"],
    )
    result = identify(
        model,
        free=options["free"],
        fix=options["fix"],
        tcp_only=options["tcp_only"],
        tolerances=options["tolerances"],
        method=options["method"],
        loss=options["loss"],
        max_nfev=options["max_nfev"],
    )
    plaus = result.plausibility()
    validation = _validate(kind, result, val, system) if val.n_rows else None
    return Run(result, validation, plaus, refusal_of(result, plaus), dict(options))


def _frame(x: Any, layout: Any) -> Any:
    from wirecal.geometry import transform_from_pose

    return transform_from_pose(np.array([x[layout.index(f"rig.{c}")] for c in _FRAME6]))


_FRAME6 = ("x", "y", "z", "rx", "ry", "rz")


def _validate(kind: str, result: Any, val: Any, rig: Any) -> dict:
    """Errors on the validation rows before and after, each robot with its own registration
    (as the ``calibrate`` command's result block)."""
    from wirecal.evaluation import error_stats, validate
    from wirecal.identification import ResidualStats, build_model
    from wirecal.kinematics import tcp_positions
    from wirecal.measurement import locate

    mdl = result.model
    before, after = mdl.robot_at(result.x_before), result.robot
    pts = _points(val, rig, kind)
    if kind in POINT_MODELS and pts is not None:
        if kind == "position":
            v = validate(
                before,
                after,
                val.q,
                pts,
                measured2base=_frame(result.x, mdl.layout),
                measured2base_before=_frame(result.x_before, mdl.layout),
            )
            pos_block = v.as_block()
            pos_block["registration"] = result.registration
            return pos_block
        pair_block = validate(before, after, val.q, pts).as_block()
        pair_block["quantity"] = "distance error"
        return pair_block
    vm = build_model(kind, mdl.robot, val.q, readings=val.readings, rig=rig)
    sb = ResidualStats.of(vm.residuals(result.x_before), vm.row_pose, vm.n_poses)
    sa = ResidualStats.of(vm.residuals(result.x), vm.row_pose, vm.n_poses)
    block: dict[str, Any] = {
        "registration": result.registration,
        "quantity": "wire reading residual",
        "per_pose_before_m": sb.per_pose_rms,
        "per_pose_after_m": sa.per_pose_rms,
        "stats": {
            "reading_before": {"rms_mm": sb.rms * 1e3, "max_mm": sb.max_abs * 1e3},
            "reading_after": {"rms_mm": sa.rms * 1e3, "max_mm": sa.max_abs * 1e3},
        },
    }
    if not hasattr(mdl, "rig_at") or getattr(mdl.rig, "n_wires", 0) < 3:
        return block
    ok_rows = np.all(np.isfinite(val.readings), axis=1)
    if ok_rows.sum() < 2:
        return block
    located = {}
    for key, x in (("before", result.x_before), ("after", result.x)):
        loc = locate(mdl.rig_at(x), val.readings[ok_rows])
        frame = _frame(x, mdl.layout)
        located[key] = (loc.ok, loc.points_in_rig @ frame[:3, :3].T + frame[:3, 3])
    both = located["before"][0] & located["after"][0]
    if both.sum() < 2:
        return block
    q = val.q[ok_rows][both]
    for key, robot in (("before", before), ("after", after)):
        err = np.linalg.norm(located[key][1][both] - tcp_positions(robot, q), axis=1)
        block[f"position_{key}_m"] = err
        block["stats"][f"position_{key}"] = error_stats(err).as_mm_dict()
    return block


def check_options(options: dict) -> dict:
    """The options with every value checked (one-line DataError naming the option)."""
    from wirecal.identification import BASE_MODES, LOSSES, METHODS, MODEL_KINDS

    unknown = sorted(set(options) - set(OPTION_DEFAULTS))
    if unknown:
        raise DataError(
            f"calibrate: unknown option(s) {', '.join(unknown)}; "
            f"known: {', '.join(OPTION_DEFAULTS)}"
        )
    out = {**OPTION_DEFAULTS, **options}
    for key, choices in (
        ("model", MODEL_KINDS),
        ("base", BASE_MODES),
        ("loss", LOSSES),
        ("method", METHODS),
        ("repeats", ("average", "weight")),
    ):
        if not isinstance(out[key], str) or out[key] not in choices:
            raise DataError(f"{key}: expected one of {', '.join(choices)}, got {out[key]!r}")
    if not isinstance(out["tcp_only"], bool):
        raise DataError(f"tcp_only: expected True or False, got {out['tcp_only']!r}")
    s = out["sigma"]
    if s is not None and not (
        isinstance(s, (int, float)) and not isinstance(s, bool) and np.isfinite(s) and s > 0
    ):
        raise DataError(f"sigma: expected a noise > 0 [m] or None, got {s!r}")
    for key in ("free", "fix"):
        v = out[key]
        if v is not None and not (
            isinstance(v, str)
            or (isinstance(v, (list, tuple)) and all(isinstance(p, str) for p in v))
        ):
            raise DataError(f"{key}: expected a glob or a list of globs (e.g. 'j*.d'), got {v!r}")
    if out["tcp_only"] and out["free"]:
        raise ModelError("tcp_only frees the tool and the frame: give it or free, not both")
    return out
