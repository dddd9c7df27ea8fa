"""Bad-input cases (api_probe.Case) of the measurement-system protocol's public names: the
ball-bar, its methods, and ``check_system``; used by test_api_bad_input.py."""

from __future__ import annotations

from api_cases_upper import _tcp
from api_probe import Case

from wirecal import measurement as m


def _bar() -> m.BallBar:
    return m.BallBar("b", (1.5, 0.0, 0.0), 1e-4, 1.0001, (0.3, 3.0))


SYSTEMS = [
    Case(
        "BallBar",
        m.BallBar,
        lambda: {"name": "b", "pivot": (1.5, 0.0, 0.0), "offset": 0.0, "reading_range": (0.3, 3)},
        {"pivot": "array", "offset": "scalar", "reading_range": "array"},
    ),
    Case(
        "BallBar.with_parameters",
        lambda values: _bar().with_parameters(values),
        lambda: {"values": _bar().parameter_values()},
        {"values": "array"},
    ),
    *(
        Case(
            f"BallBar.{meth}",
            lambda points, meth=meth: getattr(_bar(), meth)(points),
            lambda: {"points": _tcp()},
            {"points": "array"},
        )
        for meth in ("readings", "jacobians", "point_jacobian", "parameter_jacobian")
    ),
    Case(
        "BallBar.measurable",
        lambda points, margin: _bar().measurable(points, margin=margin),
        lambda: {"points": _tcp(), "margin": 0.05},
        {"points": "array", "margin": "scalar"},
    ),
    Case(
        "check_system",
        m.check_system,
        lambda: {"value": _bar(), "name": "rig"},
        {"value": "object"},
    ),
]
