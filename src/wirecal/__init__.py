"""wirecal: kinematic calibration of industrial robots with draw-wire sensors and trackers.

The package is layered (DESIGN.md section 2, ``docs/architecture.md``); each layer imports
only layers below it: ``cli > api > report > io > simulation > pipeline > planning >
evaluation > identification > measurement > kinematics > geometry``. Units are SI inside
(metres, radians); mm and degrees exist only at the edges (files, CLI flags, reports).

The Python API (:mod:`wirecal.api`, ``docs/python-api.md``) is re-exported here lazily:
``wirecal.calibrate`` imports the library on first use, so ``import wirecal`` (and the
command line's start-up) stays light::

    import wirecal
    robot = wirecal.load_robot("se4300")
    sim = wirecal.simulate(robot, "paper-3wire", n=40, n_validation=10, seed=1)
    cal = wirecal.calibrate(robot, sim, model="wire")
    cal            # the before/after table
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from wirecal._errors import (
    DataError,
    FileFormatError,
    ModelError,
    WirecalError,
)
from wirecal._version import __version__

#: Names of :mod:`wirecal.api` available as ``wirecal.<name>`` (imported on first use).
_API = (
    "Calibration",
    "Compensated",
    "Evaluation",
    "Plan",
    "Simulation",
    "calibrate",
    "compensate",
    "evaluate",
    "load_rig",
    "load_robot",
    "load_system",
    "plan",
    "read_data",
    "html_report",
    "simulate",
)

__all__ = [
    "DataError",
    "FileFormatError",
    "ModelError",
    "WirecalError",
    "__version__",
    *_API,
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from wirecal.api import (  # noqa: F401
        Calibration,
        Compensated,
        Evaluation,
        Plan,
        Simulation,
        calibrate,
        compensate,
        evaluate,
        html_report,
        load_rig,
        load_robot,
        load_system,
        plan,
        read_data,
        simulate,
    )


def __getattr__(name: str) -> Any:
    if name in _API:
        from wirecal import api

        value = getattr(api, name)
        globals()[name] = value  # later look-ups skip this function
        return value
    raise AttributeError(f"module 'wirecal' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
