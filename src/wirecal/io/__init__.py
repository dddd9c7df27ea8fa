"""File edge: YAML robot/rig files, CSV datasets, result files, and unit conversion.

mm and degrees exist here and in :mod:`wirecal.cli` / :mod:`wirecal.report` only; every
loader returns SI models and arrays. Writers are atomic (temporary file, then rename).
"""

from __future__ import annotations

from wirecal.io._common import (
    Fields,
    angle_factor,
    atomic_open,
    atomic_write,
    atomic_write_text,
    length_factor,
    read_yaml,
)
from wirecal.io._robot import (
    builtin_robot_names,
    dump_robot,
    load_robot,
    resolve_robot,
    robot_from_dict,
    robot_to_dict,
    save_robot,
)

__all__ = [
    "Fields",
    "angle_factor",
    "atomic_open",
    "atomic_write",
    "atomic_write_text",
    "builtin_robot_names",
    "dump_robot",
    "length_factor",
    "load_robot",
    "read_yaml",
    "resolve_robot",
    "robot_from_dict",
    "robot_to_dict",
    "save_robot",
]
