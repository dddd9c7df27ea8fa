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

from wirecal._errors import FileFormatError
from wirecal.identification import CalibrationResult
from wirecal.io._common import atomic_write_text
from wirecal.io._parse import read_json
from wirecal.io._robot import robot_to_dict
from wirecal.kinematics import ANGLE_FIELDS, RobotModel

FORMAT = "wirecal-result/1"
MM = 1e3
DEG = 180.0 / math.pi


def _unit_of(name: str) -> tuple[str, float]:
    last = name.rsplit(".", 1)[-1]
    if last in ANGLE_FIELDS:
        return "deg", DEG
    if last == "scale":
        return "1", 1.0
    return "mm", MM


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


def identification_block(result: CalibrationResult) -> dict[str, Any]:
    """The ``identification`` block of a calibrated robot file (mm, deg)."""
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
    return _clean(
        {
            "method": f"{result.model.name} ({result.method}, loss {result.loss})",
            # the identified measurement frame and instrument (mm, deg): the base frame of
            # the calibrated robot is tied to them where j1.d/j1.theta trade with rig.z/rz
            "instrument": instrument,
            "identified": result.identified_names,
            "std": std,
            "std_units": "mm for lengths, deg for angles",
            "fixed": {f.name: f.describe() for f in ident.fixed},
            "rank": ident.rank,
            "converged": result.success,
            "residual_rms_mm": result.after.rms * MM,
        }
    )


def calibrated_robot(result: CalibrationResult) -> RobotModel:
    """The identified robot with its ``identification`` block in the metadata."""
    robot = result.robot
    meta = dict(robot.metadata)
    meta["identification"] = identification_block(result)
    return robot.replace(metadata=meta, name=f"{robot.name}-calibrated")


def result_to_dict(
    result: CalibrationResult,
    *,
    dataset_file: str = "",
    validation: dict[str, Any] | None = None,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The JSON mapping of a calibration (mm, deg).

    ``validation`` (optional) is a mapping with per-pose errors before/after [m] and any
    statistics; it is written with lengths converted to mm by the caller's keys ending in
    ``_m`` (renamed to ``_mm``).
    """
    model = result.model
    ident = result.identifiability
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
            }
        )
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
                {"name": f.name, "combination": f.combination, "text": f.describe()}
                for f in ident.fixed
            ],
        },
        "correlation": {
            "names": [result.layout.names[c] for c in cols],
            "matrix": corr,
            "pairs_above_0.9": [list(p) for p in result.correlations],
        },
        "observability_o1": result.observability_o1,
        "residuals": {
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
            "chi2": result.chi2,
        },
        "outlier_poses": (result.outlier_poses + 1).tolist(),
        "calibration_axes_deg": np.where(
            model.robot.revolute_axes, np.rad2deg(model.q), model.q * MM
        ),
        "calibration_axes_units": ["deg" if r else "mm" for r in model.robot.revolute_axes],
        "nominal_robot": robot_to_dict(model.robot),
        "calibrated_robot": robot_to_dict(calibrated_robot(result)),
    }
    if validation is not None:
        out["validation"] = _mm_keys(validation)
    if extra:
        out.update(extra)
    return _clean(out)


def _mm_keys(block: dict[str, Any]) -> dict[str, Any]:
    out = {}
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
