"""Geometry: SE(3)/SO(3) on arrays, rigid registration, line/circle/plane fits.

Pure numerics with no knowledge of robots or sensors. Everything is batch-first:
transforms ``(n, 4, 4)``, rotations ``(n, 3, 3)``, points ``(n, 3)``; SI units.
"""

from __future__ import annotations

from wirecal.geometry._fit import (
    CircleFit,
    LineFit,
    PlaneFit,
    check_points,
    fit_circle,
    fit_line,
    fit_plane,
)
from wirecal.geometry._registration import RigidFit, fit_rigid_transform
from wirecal.geometry._se3 import (
    matrix_from_euler_zyx,
    pose_from_transform,
    rot_x,
    rot_y,
    rot_z,
    transform_from_pose,
    transform_from_rotation_translation,
)

__all__ = [
    "CircleFit",
    "LineFit",
    "PlaneFit",
    "RigidFit",
    "check_points",
    "fit_circle",
    "fit_line",
    "fit_plane",
    "fit_rigid_transform",
    "matrix_from_euler_zyx",
    "pose_from_transform",
    "rot_x",
    "rot_y",
    "rot_z",
    "transform_from_pose",
    "transform_from_rotation_translation",
]
