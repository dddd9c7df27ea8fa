"""Kinematics: DH / modified-DH / Hayati joints, joint coupling, the immutable robot model,
forward kinematics, analytic parameter and axis Jacobians, and inverse kinematics.

All quantities are SI (metres, radians); FK and Jacobians are vectorised over poses.
"""

from __future__ import annotations

from wirecal.kinematics._convert import dh_from_mdh, mdh_from_dh
from wirecal.kinematics._fk import (
    axis_jacobian,
    flange_poses,
    joint_frames,
    parameter_jacobian,
    tcp_poses,
    tcp_positions,
)
from wirecal.kinematics._ik import IKResult, ik_numeric, ik_se4300
from wirecal.kinematics._layout import ANGLE_FIELDS, ParameterLayout
from wirecal.kinematics._model import (
    BASE_FIELDS,
    JOINT_FIELDS,
    TOOL_FIELDS,
    Axis,
    Joint,
    RobotModel,
    coupling_from_mapping,
    robot_parameter_names,
)
from wirecal.kinematics._structure import describe_structure, parallel_axis_pairs


def robot_layout(robot: RobotModel) -> ParameterLayout:
    """The :class:`ParameterLayout` of every kinematic quantity of ``robot``."""
    return ParameterLayout(robot_parameter_names(robot))


__all__ = [
    "ANGLE_FIELDS",
    "BASE_FIELDS",
    "JOINT_FIELDS",
    "TOOL_FIELDS",
    "Axis",
    "IKResult",
    "Joint",
    "ParameterLayout",
    "RobotModel",
    "axis_jacobian",
    "coupling_from_mapping",
    "describe_structure",
    "dh_from_mdh",
    "flange_poses",
    "ik_numeric",
    "ik_se4300",
    "joint_frames",
    "mdh_from_dh",
    "parallel_axis_pairs",
    "parameter_jacobian",
    "robot_layout",
    "robot_parameter_names",
    "tcp_poses",
    "tcp_positions",
]
