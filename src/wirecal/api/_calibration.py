"""The :class:`Calibration` a notebook user gets from :func:`wirecal.api.calibrate`: the
before/after table as its ``repr``, the identified parameters in mm and degrees, the
calibrated robot, and the way to files (``save``) and to the HTML report."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from wirecal.api._table import MM_PER_M, num, text_table
from wirecal.kinematics import RobotModel

#: validation stats keys -> label of the before/after table
_VALIDATION_ROWS = (
    ("position", "validation position error"),
    ("distance", "validation distance error"),
    ("reading", "validation wire reading residual"),
)


def edge_view(name: str) -> tuple[str, float]:
    """The unit a person reads parameter ``name`` in (``mm``, ``deg``, ``1`` …) and the
    factor from SI to it (:func:`wirecal.kinematics.unit_info`: the one unit decider)."""
    from wirecal.kinematics import unit_info

    info = unit_info(name)
    return info.edge, info.to_edge


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if hasattr(value, "to_dict"):
        return _jsonable(value.to_dict())
    if hasattr(value, "as_block"):
        return _jsonable(value.as_block())
    return str(value)


def validation_block(validation: Any) -> dict | None:
    """The validation outcome as the result file's mapping (``stats`` in mm)."""
    if validation is None:
        return None
    if isinstance(validation, Mapping):
        return dict(validation)
    if hasattr(validation, "as_block"):
        return dict(validation.as_block())
    if hasattr(validation, "to_dict"):
        return dict(validation.to_dict())
    return None


@dataclass(frozen=True, repr=False, eq=False)
class Calibration:
    """One calibration: the nominal robot, the data, the system and the run's outcome.

    Attributes
    ----------
    nominal : RobotModel — the robot before calibration
    run : the pipeline's calibration run (``result``, ``validation``, ``plausibility``,
        ``refusal``)
    data : Dataset — every row given (calibration and validation rows)
    system : the measurement system, or None for measured points
    """

    nominal: RobotModel
    run: Any
    data: Any
    system: Any = None

    # -- the run's parts --------------------------------------------------------------
    @property
    def result(self) -> Any:
        """The :class:`wirecal.identification.CalibrationResult` (SI)."""
        return self.run.result

    @property
    def validation(self) -> Any:
        return self.run.validation

    @property
    def plausibility(self) -> Any:
        return self.run.plausibility

    @property
    def refusal(self) -> str:
        """Why the calibrated robot must not be used ('' when it may)."""
        return str(self.run.refusal)

    @property
    def ok(self) -> bool:
        """Converged, and no std or change beyond its tolerance that no frame/tool trade
        explains: the calibrated robot may be written and used."""
        return self.refusal == ""

    @property
    def calibrated_robot(self) -> RobotModel:
        """The calibrated :class:`RobotModel` (identified values, nominal elsewhere)."""
        return self.result.robot

    @property
    def model(self) -> str:
        return str(self.result.model.name)

    # -- numbers a person reads -------------------------------------------------------
    def parameters(self) -> list[dict[str, Any]]:
        """The identified parameters: one mapping per parameter with its ``unit`` (mm, deg
        or 1) and ``nominal``, ``identified``, ``change``, ``std``, ``tolerance`` in it."""
        res = self.result
        layout = res.layout
        flags: dict[str, list[str]] = {}
        for f in self.plausibility.flags:
            flags.setdefault(f.name, []).append(f.kind)
        out = []
        for k in np.flatnonzero(res.identifiability.identifiable):
            name = layout.names[k]
            unit, f = edge_view(name)
            x0, x = float(res.model.x0[k]), float(res.x[k])
            out.append(
                {
                    "name": name,
                    "unit": unit,
                    "nominal": x0 * f,
                    "identified": x * f,
                    "change": (x - x0) * f,
                    "std": float(res.std[k]) * f,
                    "tolerance": float(res.tolerances[k]) * f if res.change_checked[k] else None,
                    "flags": flags.get(name, []),
                }
            )
        return out

    def before_after(self) -> list[tuple[str, float, float]]:
        """``(quantity [mm], before, after)`` rows: the calibration residuals and, with
        validation rows, the validation errors — each robot with its own registration."""
        res = self.result
        q = res.quantity
        rows = [
            (f"calibration {q} RMS [mm]", res.before.rms * MM_PER_M, res.after.rms * MM_PER_M),
            (
                f"calibration {q} max [mm]",
                res.before.max_abs * MM_PER_M,
                res.after.max_abs * MM_PER_M,
            ),
        ]
        block = validation_block(self.validation) or {}
        stats = block.get("stats") or {}
        for key, label in _VALIDATION_ROWS:
            if key == "reading" and block.get("quantity"):
                label = f"validation {block['quantity']}"  # the system's reading, by name
            b, a = stats.get(f"{key}_before"), stats.get(f"{key}_after")
            if not b or not a:
                continue
            for stat in ("rms_mm", "mean_mm", "max_mm"):
                if stat in b and stat in a:
                    rows.append((f"{label} {stat[:-3]} [mm]", float(b[stat]), float(a[stat])))
        return rows

    def before_after_table(self) -> str:
        return text_table(
            ["quantity", "before", "after"],
            [(label, num(b), num(a)) for label, b, a in self.before_after()],
        )

    def parameter_table(self) -> str:
        rows = [
            (
                p["name"],
                p["unit"],
                num(p["nominal"], 6),
                num(p["identified"], 6),
                num(p["std"], 3),
                " ".join(f"!{k}" for k in p["flags"]),
            )
            for p in self.parameters()
        ]
        return text_table(["parameter", "unit", "nominal", "identified", "std", "flag"], rows)

    def summary(self) -> str:
        """What the ``repr`` shows: the model, the before/after table, the verdict."""
        res = self.result
        ident = res.identifiability
        head = (
            f"Calibration of {self.nominal.name!r}: {self.model} model, {res.model.n_poses} "
            f"poses; {ident.rank} of {int(ident.free.sum())} free parameters identifiable; "
            f"{'converged' if res.success else 'NOT converged'}"
        )
        lines = [head, f"weighting: {self.run.weighting.description()}", self.before_after_table()]
        lines += [f"  note: {n}" for n in self.run.notes]
        if self.run.selection is not None:
            lines.append(self.run.selection.table())
        for text in ident.messages()[:6]:
            lines.append(f"  • {text}")
        if res.chi2:
            c = res.chi2
            from wirecal.identification import chi2_line

            lines.append(f"{chi2_line(c)} against the stated noise: {c['interpretation']}")
        lines.append(f"plausibility: {self.plausibility.summary}")
        if self.refusal:
            lines.append(f"not usable as a calibrated robot: {self.refusal}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.summary()

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:  # IPython
        p.text(self.summary())

    # -- files and mappings -----------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-able mapping, SI (m, rad): parameters, before/after, validation, verdict."""
        res = self.result
        names = res.layout.names
        return _jsonable(
            {
                "format": "wirecal-api-calibration/1",
                "units": "SI (m, rad)",
                "robot": self.nominal.name,
                "model": self.model,
                "n_poses": res.model.n_poses,
                "success": bool(res.success),
                "message": res.message,
                "parameters": {
                    n: {
                        "nominal": float(res.model.x0[k]),
                        "value": float(res.x[k]),
                        "std": float(res.std[k]),
                    }
                    for k, n in enumerate(names)
                    if res.identifiability.identifiable[k]
                },
                "before": {"rms": res.before.rms, "max": res.before.max_abs},
                "after": {"rms": res.after.rms, "max": res.after.max_abs},
                "registration": res.registration,
                "quantity": res.quantity,
                "validation": _si_validation(validation_block(self.validation)),
                "plausibility": self.plausibility.summary,
                "refusal": self.refusal,
                "weighting": self.run.weighting.description(),
                "notes": list(self.run.notes),
                "options": self.run.options.to_dict(),
                "term_selection": None
                if self.run.selection is None
                else self.run.selection.to_dict(),
            }
        )

    def result_dict(self) -> dict[str, Any]:
        """The ``wirecal-result/1`` mapping (mm, deg) that ``wirecal calibrate --json``
        writes and :func:`wirecal.api.report` reads."""
        from wirecal.io import result_to_dict, rig_to_dict

        extra: dict[str, Any] = {"rig": rig_to_dict(self.system)} if self.system is not None else {}
        extra["weighting"] = self.run.weighting.description()
        cal_rows = self._calibration_rows()
        return result_to_dict(
            self.result,
            dataset_file=self.data.file,
            validation=validation_block(self.validation),
            extra=extra,
            rows=cal_rows,
            plaus=self.plausibility,
        )

    def _calibration_rows(self) -> Any:
        rows = self.run.calibration_rows
        return rows if rows.shape[0] == self.result.model.n_poses else None

    def save(self, robot: Any = None, json_file: Any = None, *, force: bool = False) -> None:
        """Write the calibrated robot YAML and/or the result JSON (both or neither).

        A result that must not be used (``refusal``) is not written as a calibrated robot
        unless ``force``: a :class:`~wirecal._errors.DataError` says why, nothing is
        written."""
        from wirecal._errors import DataError
        from wirecal.api._inputs import out_path
        from wirecal.io import atomic_write_many, calibrated_robot, dump_robot

        if robot is None and json_file is None:
            raise DataError("save: give robot=PATH and/or json_file=PATH")
        texts: dict[str | os.PathLike[str], str | bytes] = {}
        if robot is not None:
            if self.refusal and not force:
                raise DataError(f"calibrated robot not written: {self.refusal} (force=True)")
            texts[out_path(robot, "robot")] = dump_robot(
                calibrated_robot(self.result, self.plausibility)
            )
        if json_file is not None:
            text = json.dumps(self.result_dict(), indent=1, allow_nan=False) + "\n"
            texts[out_path(json_file, "json_file")] = text
        atomic_write_many(texts)


def _si_validation(block: dict | None) -> dict | None:
    """Validation per-pose errors in m (keys ``*_m``), stats converted from mm to m."""
    if block is None:
        return None
    out: dict[str, Any] = {}
    for k, v in block.items():
        if k == "stats":
            out["stats"] = {
                name: {
                    (s[:-3] if s.endswith("_mm") else s): (x / MM_PER_M if s.endswith("_mm") else x)
                    for s, x in d.items()
                }
                for name, d in v.items()
            }
        elif k.endswith("_m") or isinstance(v, str):
            out[k] = v
    return out
