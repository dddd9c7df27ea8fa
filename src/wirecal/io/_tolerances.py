"""The ``tolerances:`` key of a robot file: plausible deviations of parameters from nominal.

In the file, a mapping of parameter names or glob patterns (``j*.d``, ``tool.*``) — or the
kinds ``length``, ``angle`` — to values in the file's units::

    tolerances: {length: 5, angle: 1, "j*.d": 2, "tool.*": 50}

Inside, :attr:`RobotModel.tolerances` holds exact names with SI values; written back, the
exact names in the file's units.
"""

from __future__ import annotations

from typing import Any

from wirecal._errors import DataError, FileFormatError
from wirecal.identification import expand_tolerances
from wirecal.io._common import angle_factor, length_factor
from wirecal.kinematics import RobotModel, parameter_unit, robot_parameter_names


def robot_with_tolerances(
    robot: RobotModel, spec: Any, length_unit: str, angle_unit: str, file: str
) -> RobotModel:
    """``robot`` with the ``tolerances`` mapping of its file (values in the file's units)."""
    if spec is None:
        return robot
    try:
        tol = expand_tolerances(
            robot_parameter_names(robot),
            spec,
            length_factor=length_factor(length_unit),
            angle_factor=angle_factor(angle_unit),
        )
    except DataError as exc:
        raise FileFormatError(f"{file}: field 'tolerances': {exc}") from None
    return robot.replace(tolerances=tuple(tol.items()))


def tolerances_to_dict(robot: RobotModel, length_unit: str, angle_unit: str) -> dict[str, Any]:
    """The ``tolerances`` mapping of ``robot`` in the given units (exact names)."""
    lf, af = length_factor(length_unit), angle_factor(angle_unit)
    out = {}
    for name, value in robot.tolerances:
        factor = {"m": lf, "rad": af}.get(parameter_unit(name), 1.0)  # others are SI in files
        out[name] = float(value / factor)
    return out
