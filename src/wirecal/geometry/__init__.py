"""Geometry: SE(3)/SO(3) on arrays, rigid registration, line/circle/plane fits, and the
argument checks every layer uses (points, rotations, transforms, numbers).

Pure numerics with no knowledge of robots or sensors. Everything is batch-first:
transforms ``(n, 4, 4)``, rotations ``(n, 3, 3)``, points ``(n, 3)``; SI units.
"""

from __future__ import annotations

from wirecal.geometry._checks import (
    RIGID_TOL,
    as_float_array,
    check_array,
    check_batch,
    check_finite,
    check_instance,
    check_int,
    check_points,
    check_rotation,
    check_scalar,
    check_transform,
    check_vector,
)
from wirecal.geometry._fit import (
    CircleFit,
    LineFit,
    PlaneFit,
    fit_circle,
    fit_line,
    fit_plane,
)
from wirecal.geometry._registration import RigidFit, fit_rigid_transform
from wirecal.geometry._se3 import (
    invert_transform,
    matrix_from_euler_zyx,
    pose_from_transform,
    rot_x,
    rot_y,
    rot_z,
    transform_from_pose,
    transform_from_rotation_translation,
    transform_points,
)

__all__ = [
    "RIGID_TOL",
    "CircleFit",
    "LineFit",
    "PlaneFit",
    "RigidFit",
    "as_float_array",
    "check_array",
    "check_batch",
    "check_finite",
    "check_instance",
    "check_int",
    "check_points",
    "check_rotation",
    "check_scalar",
    "check_transform",
    "check_vector",
    "fit_circle",
    "fit_line",
    "fit_plane",
    "fit_rigid_transform",
    "invert_transform",
    "matrix_from_euler_zyx",
    "pose_from_transform",
    "rot_x",
    "rot_y",
    "rot_z",
    "transform_from_pose",
    "transform_from_rotation_translation",
    "transform_points",
]
