"""Calibration result files: the JSON result and the calibrated robot YAML.

The JSON is the hand-over to ``wirecal report`` and to other tools; it is self-contained
(nominal and calibrated robots, poses, residuals, validation errors). Units at this edge:
lengths in mm, angles in degrees, dimensionless scale factors as they are; every block
declares them (``"length_unit": "mm", "angle_unit": "deg"``).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np

from wirecal._errors import DataError, FileFormatError
from wirecal.identification import CalibrationResult, Plausibility, plausibility
from wirecal.io._common import atomic_write_text
from wirecal.io._parse import read_json
from wirecal.io._robot import robot_to_dict
from wirecal.kinematics import RobotModel, edge_unit

FORMAT = "wirecal-result/1"
MM = 1e3
DEG = 180.0 / math.pi
#: Above this many poses the per-pose arrays are left out of the JSON unless asked for.
DETAIL_AUTO_MAX_POSES = 2000
#: How ``outlier_poses`` are numbered in the JSON (and on the console).
OUTLIER_NUMBERING = (
    "file line (1-based, counting comment and header lines) of the first row of each pose; "
    "outlier_pose_indices are the 0-based pose indices of the API (CalibrationResult."
    "outlier_poses)"
)


def _unit_of(name: str) -> tuple[str, float]:
    """(edge unit, factor from SI) of a parameter: mm, deg, 1 … (``kinematics.edge_unit``)."""
    return edge_unit(name)


def _clean(value: Any) -> Any:
    """JSON-safe: NaN/inf become None, numpy scalars/arrays become Python."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, np.generic):
        return _clean(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def plausibility_block(plaus: Plausibility) -> dict[str, Any]:
    """The ``plausibility`` mapping of the result JSON and the calibrated file (mm, deg)."""
    flags = []
    for f in plaus.flags:
        unit, k = _unit_of(f.name)
        flags.append(
            {
                "name": f.name,
                "check": f.kind,
                "unit": unit,
                "change": f.change * k,
                "tolerance": f.tolerance * k,
                "std": f.std * k,
                "cause": f.cause,
                "text": f.text,
            }
        )
    return _clean({"ok": plaus.ok, "flags": flags, "summary": plaus.summary})


def _angular_noise(model: Any) -> dict[str, Any]:
    """A pose model's stated angular noise (deg per orientation component of one reading) and
    where it was stated; {} for the other models."""
    sigma = getattr(model, "angular_sigma", None)
    if sigma is None:
        return {}
    return {
        "stated_angular_sigma_deg": math.degrees(sigma),
        "stated_angular_sigma_source": getattr(model, "angular_source", ""),
    }


def identification_block(
    result: CalibrationResult, plaus: Plausibility | None = None
) -> dict[str, Any]:
    """The ``identification`` block of a calibrated robot file (mm, deg)."""
    plaus = plaus if plaus is not None else plausibility(result)
    ident = result.identifiability
    std = {}
    for name, s in zip(result.layout.names, result.std, strict=True):
        if np.isfinite(s):
            _, f = _unit_of(name)
            std[name] = float(s * f)
    n_robot = result.model.n_robot
    instrument = {}
    for name, value in zip(result.layout.names[n_robot:], result.x[n_robot:], strict=True):
        _, f = _unit_of(name)
        instrument[name] = float(value * f)
    tool = {n: float(result.x[result.layout.index(n)] * MM) for n in ("tool.x", "tool.y", "tool.z")}
    from wirecal.pipeline._folds import axis_ranges_block

    robot = result.model.robot  # the calibration poses' axis ranges: evaluate's extrapolation
    ranges = axis_ranges_block(robot.axis_names, robot.revolute_axes, result.model.q)
    return _clean(
        {
            "method": f"{result.model.name} ({result.method}, loss {result.loss})",
            # the identified measurement frame and instrument (mm, deg): what traded with the
            # robot's base (j1.d with rig.z, j1.theta with rig.rz) is here, not in the robot
            "instrument": instrument,
            "base": result.model.base,
            "tool_mm": tool,
            "identified": result.identified_names,
            "std": std,
            "std_units": "mm for lengths, deg for angles",
            "fixed": {f.name: f.describe() for f in ident.fixed},
            "rank": ident.rank,
            "converged": result.success,
            "residual_rms_mm": result.after.rms * MM,
            "plausibility": plausibility_block(plaus),
            **_angular_noise(result.model),
            **ranges,
        }
    )


def calibrated_robot(result: CalibrationResult, plaus: Plausibility | None = None) -> RobotModel:
    """The identified robot with its ``identification`` block in the metadata."""
    robot = result.robot
    meta = dict(robot.metadata)
    meta["identification"] = identification_block(result, plaus)
    return robot.replace(metadata=meta, name=f"{robot.name}-calibrated")


#: The per-pose arrays of the all-pairs summary (left out with the other per-pose details).
_PER_POSE_PAIRS = ("per_pose_pairs_rms_mm", "per_pose_pairs_max_mm")


def _pairs_block(result: CalibrationResult, numbers: Any, numbering: str) -> dict[str, Any]:
    """The all-pairs distance model's residual summary (mm): the worst pairs by pose
    number, RMS and max |r| of every pair each pose belongs to; without the per-pair list
    when the result has none (``after_mm`` then left out, and the note says so)."""
    pr = result.pair_residuals
    assert pr is not None
    listed = result.residuals.size == pr.n_pairs
    note = (
        f"all {pr.n_pairs:,} pair residuals (distance of poses i < j) are "
        + ("listed in after_mm and " if listed else "not listed; they are ")
        + f"summarised per pose (per_pose_pairs_*: every pair a pose belongs to) and by the "
        f"{len(pr.worst_residual)} largest |r| (worst_pairs, poses numbered as outlier_poses)"
    )
    block: dict[str, Any] = {
        "pairs_note": note,
        "n_pairs": pr.n_pairs,
        "worst_pairs": [
            {"poses": [int(numbers[i]), int(numbers[j])], "residual_mm": float(r) * MM}
            for (i, j), r in zip(pr.worst, pr.worst_residual, strict=True)
        ],
        "worst_pairs_numbering": numbering,
        "per_pose_pairs_rms_mm": pr.involved_rms * MM,
        "per_pose_pairs_max_mm": pr.involved_max * MM,
    }
    return block


def result_to_dict(
    result: CalibrationResult,
    *,
    dataset_file: str = "",
    validation: dict[str, Any] | None = None,
    extra: dict[str, Any] | None = None,
    rows: Any = None,
    detail: bool | None = None,
    plaus: Plausibility | None = None,
) -> dict[str, Any]:
    """The JSON mapping of a calibration (mm, deg).

    ``validation`` (optional) is a mapping with per-pose errors before/after [m] and any
    statistics; it is written with lengths converted to mm by the caller's keys ending in
    ``_m`` (renamed to ``_mm``). ``rows`` (optional, shape (n_poses,)) are the file lines
    of the calibration poses, which name the outlier poses (else pose numbers 1 … n).
    ``detail``: include the per-pose and per-row arrays (residuals per pose and row, the
    calibration axes, per-pose validation errors); ``None`` includes them up to
    :data:`DETAIL_AUTO_MAX_POSES` poses. ``plaus``: the plausibility to write (default:
    :func:`wirecal.identification.plausibility` of ``result``).
    """
    model = result.model
    ident = result.identifiability
    plaus = plaus if plaus is not None else plausibility(result)
    if detail is None:
        detail = model.n_poses <= DETAIL_AUTO_MAX_POSES
    flagged = {(f.name, f.kind) for f in plaus.flags}
    params = []
    for k, name in enumerate(result.layout.names):
        unit, f = _unit_of(name)
        status = (
            "identified" if ident.identifiable[k] else ("fixed" if ident.free[k] else "not free")
        )
        params.append(
            {
                "name": name,
                "unit": unit,
                "nominal": model.x0[k] * f,
                "value": result.x[k] * f,
                "error": (result.x[k] - model.x0[k]) * f,
                "std": result.std[k] * f,
                "status": status,
                "tolerance": result.tolerances[k] * f,
                "change_checked": bool(result.change_checked[k]),
                "exceeds_tolerance": (name, "change") in flagged,
                "std_exceeds_tolerance": (name, "std") in flagged,
            }
        )
    if rows is None:
        lines = result.outlier_poses + 1
        numbering = "pose number (1-based) in the calibration data"
    else:
        r = np.asarray(rows)
        if r.shape != (model.n_poses,):
            raise DataError(f"rows: expected {model.n_poses} file lines, got shape {r.shape}")
        lines, numbering = r[result.outlier_poses], OUTLIER_NUMBERING
    cols = np.flatnonzero(ident.identifiable)
    d = np.sqrt(np.diag(result.covariance)) if cols.size else np.zeros(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = result.covariance / np.outer(d, d) if cols.size else np.zeros((0, 0))
    out: dict[str, Any] = {
        "format": FORMAT,
        "length_unit": "mm",
        "angle_unit": "deg",
        "model": model.name,
        "method": result.method,
        "loss": result.loss,
        "success": result.success,
        "message": result.message,
        "nfev": result.nfev,
        "dataset": dataset_file,
        "n_poses": model.n_poses,
        "n_residuals": model.n_residuals,
        "parameters": params,
        "identifiability": {
            "rank": ident.rank,
            "rtol": ident.rtol,
            "singular_values_scaled": ident.singular_values,
            "gap": ident.gap,
            "condition": ident.condition,
            "fixed": [
                {
                    "name": f.name,
                    "combination": f.combination,
                    "reason": f.reason,
                    "text": f.describe(),
                }
                for f in ident.fixed
            ],
        },
        "plausibility": plausibility_block(plaus),
        "correlation": {
            "names": [result.layout.names[c] for c in cols],
            "matrix": corr,
            "pairs_above_0.9": [list(p) for p in result.correlations],
        },
        "observability_o1": result.observability_o1,
        "residuals": {
            "quantity": result.quantity,
            "registration": result.registration,
            "before_rms_mm": result.before.rms * MM,
            "before_max_mm": result.before.max_abs * MM,
            "after_rms_mm": result.after.rms * MM,
            "after_max_mm": result.after.max_abs * MM,
            "per_pose_before_mm": result.before.per_pose_rms * MM,
            "per_pose_after_mm": result.after.per_pose_rms * MM,
            "after_mm": result.residuals * MM,
            "sigma_hat_mm": result.sigma_hat * MM,
            "dof": result.dof,
            "stated_sigma_mm": model.sigma * MM if model.sigma else None,
            **_angular_noise(model),
            "chi2": result.chi2,
        },
        "outlier_poses": np.asarray(lines).tolist(),
        "outlier_numbering": numbering,
        "outlier_pose_indices": result.outlier_poses.tolist(),
        "detail": bool(detail),
        "calibration_axes_deg": np.where(
            model.robot.revolute_axes, np.rad2deg(model.q), model.q * MM
        ),
        "calibration_axes_units": ["deg" if r else "mm" for r in model.robot.revolute_axes],
        "nominal_robot": robot_to_dict(model.robot),
        "calibrated_robot": robot_to_dict(calibrated_robot(result, plaus)),
    }
    if result.pair_residuals is not None:
        numbers = np.arange(1, model.n_poses + 1) if rows is None else np.asarray(rows)
        out["residuals"].update(_pairs_block(result, numbers, numbering))
        if result.residuals.size != result.pair_residuals.n_pairs:  # not formed: summarised
            out["residuals"].pop("after_mm")
    if validation is not None:
        out["validation"] = _mm_keys(validation)
    if not detail:
        for key in (*_PER_POSE_PAIRS, "per_pose_before_mm", "per_pose_after_mm", "after_mm"):
            out["residuals"].pop(key, None)
        out.pop("calibration_axes_deg")
        for key in [k for k in out.get("validation", {}) if k != "stats" and k.endswith("_mm")]:
            out["validation"].pop(key)
        out["detail_note"] = (
            f"per-pose details left out ({model.n_poses} poses); ask for them to include "
            "the residuals per pose and row and the calibration axes"
        )
    if extra:
        out.update(extra)
    return _clean(out)


def _mm_keys(block: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in block.items():
        if isinstance(v, dict):
            out[k] = _mm_keys(v)
        elif k.endswith("_m"):
            out[k[:-2] + "_mm"] = np.asarray(v, dtype=float) * MM
        else:
            out[k] = v
    return out


def save_result_json(path: str | os.PathLike[str], data: dict[str, Any]) -> None:
    """Write a result mapping as JSON, atomically."""
    atomic_write_text(path, json.dumps(_clean(data), indent=1, allow_nan=False) + "\n")


def load_result_json(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a result JSON written by :func:`save_result_json` (size, depth, number and
    duplicate-key limits of :func:`wirecal.io._parse.read_json`)."""
    data = read_json(path)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise FileFormatError(f"{path}: field 'format': expected {FORMAT!r}")
    return data
