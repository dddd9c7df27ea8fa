"""The ``error_terms`` key of robot files: joint error terms beyond the geometric model.

::

    error_terms:            # optional; joint → terms (wirecal.kinematics.JOINT_TERMS)
      j2: [scale]           # enabled, nominal value 0
      j3: {scale: 1.2e-4}   # with a value, as a calibrated robot file writes it

A joint is named ``j2`` (its position in the chain, 1-based) or by its name. Values of
parameters whose unit is a length or an angle are in the file's ``length_unit`` /
``angle_unit``; every other unit (a scale is dimensionless) is SI as it stands.
"""

from __future__ import annotations

from typing import Any

from wirecal._errors import ModelError
from wirecal.io._common import Fields, angle_factor, length_factor
from wirecal.kinematics import RobotModel, parameter_unit, split_term_name
from wirecal.kinematics._terms import terms_from_spec

#: Largest plausible dimensionless term value in a robot file (a scale s: θ = θ₀ + (1+s)q).
MAX_SCALE = 0.1


def _factor(name: str, length_unit: str, angle_unit: str) -> float:
    """SI value = file value · factor."""
    unit = parameter_unit(name)
    if unit == "m":
        return length_factor(length_unit)
    if unit == "rad":
        return angle_factor(angle_unit)
    return 1.0


def robot_with_error_terms(
    robot: RobotModel, top: Fields, length_unit: str, angle_unit: str
) -> RobotModel:
    """``robot`` with the file's ``error_terms`` (none when the key is absent)."""
    if not top.has("error_terms"):
        return robot
    try:
        spec = top.get("error_terms")
        if not isinstance(spec, dict):
            raise ModelError(f"expected a mapping {{joint: [term, …]}}, got {spec!r:.40}")
        values = terms_from_spec(robot, spec)
        pairs = []
        for name, value in values.items():
            number = 0.0 if value is None else value
            if isinstance(number, bool) or not isinstance(number, int | float):
                raise ModelError(f"{name}: expected a number, got {number!r}")
            si = float(number) * _factor(name, length_unit, angle_unit)
            if parameter_unit(name) == "1" and not abs(si) <= MAX_SCALE:
                raise ModelError(
                    f"{name}: {si:g} is not a plausible scale error (|s| ≤ {MAX_SCALE:g}: "
                    "a gear ratio that far off is a wrong ratio in the robot file, not an "
                    "error to calibrate)"
                )
            pairs.append((name, si))
        return robot.replace(terms=tuple(pairs))
    except ModelError as exc:
        raise top.error("error_terms", str(exc)) from None


def error_terms_to_dict(robot: RobotModel, length_unit: str, angle_unit: str) -> dict[str, Any]:
    """The ``error_terms`` mapping of ``robot`` in the file's units (``{j2: {scale: …}}``)."""
    groups: dict[tuple[str, str], dict[str, float]] = {}
    for name, value in robot.terms:
        split = split_term_name(name)
        if split is None:  # pragma: no cover - the model checked its terms
            raise ModelError(f"robot {robot.name!r}: unknown joint term parameter {name!r}")
        index, term, suffix = split
        factor = _factor(name, length_unit, angle_unit)
        groups.setdefault((f"j{index + 1}", term.name), {})[suffix] = float(value / factor)
    out: dict[str, dict[str, Any]] = {}
    for (joint, term_name), values in groups.items():
        # a one-parameter term named like its parameter (scale) is written {scale: value}
        single = list(values) == [term_name]
        out.setdefault(joint, {})[term_name] = values[term_name] if single else values
    return out
