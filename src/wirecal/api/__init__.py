"""The Python API: one call per step of a calibration, for notebooks and scripts.

``load_robot`` / ``load_system`` → ``read_data`` → ``plan`` → ``simulate`` → ``calibrate``
→ ``evaluate`` → ``compensate`` → ``html_report``. Every call takes paths (or built-in names)
and objects alike and returns an object whose ``repr`` is a readable summary (mm, deg) and
whose ``to_dict()`` is JSON-able (SI). Values in and out are SI (m, rad); bad input raises
a :class:`wirecal.WirecalError` (a ``DataError``/``ModelError``, also a ``ValueError``).

The layer sits between :mod:`wirecal.cli` and :mod:`wirecal.report`; see
``docs/python-api.md``.
"""

from __future__ import annotations

from wirecal.api._calibration import Calibration
from wirecal.api._evaluate import compensate, evaluate, html_report
from wirecal.api._results import Compensated, Evaluation, ModelAccuracy, Plan, Simulation
from wirecal.api._steps import (
    calibrate,
    load_rig,
    load_robot,
    load_system,
    plan,
    read_data,
    simulate,
)

__all__ = [
    "Calibration",
    "Compensated",
    "Evaluation",
    "ModelAccuracy",
    "Plan",
    "Simulation",
    "calibrate",
    "compensate",
    "evaluate",
    "html_report",
    "load_rig",
    "load_robot",
    "load_system",
    "plan",
    "read_data",
    "simulate",
]
