"""Robot files (DESIGN.md section 5): load and write ``robot.yaml``.

Units are converted here and only here: the file declares ``length_unit`` (mm|m) and
``angle_unit`` (deg|rad); the model inside is SI. Errors name the file and the field and say
what was expected, as one line (:class:`FileFormatError`).

A file::

    name: se4300
    convention: dh            # dh | mdh
    length_unit: mm
    angle_unit: deg
    joints:                   # base to flange; beta optional (Hayati), kind optional
      - {name: j1, a: 390, d: 0, alpha: -90, theta: 0}
    axes:                     # optional: default one per joint, unlimited
      - {name: q1, limits: [-160, 160]}
    coupling:                 # optional, per joint {axis: coefficient}; default identity
      - {q1: 1}
    tool: [0, 0, 0]           # TCP in the flange frame
    base: [0, 0, 0, 0, 0, 0]  # base2world [x, y, z, rx, ry, rz] = Trans·Rz·Ry·Rx
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from wirecal._errors import FileFormatError, ModelError
from wirecal.io._common import (
    Fields,
    angle_factor,
    atomic_write_text,
    builtin_names,
    dump_yaml,
    from_si,
    length_factor,
    read_yaml,
    resolve_builtin,
    to_si,
)
from wirecal.io._tolerances import robot_with_tolerances, tolerances_to_dict
from wirecal.kinematics import JOINT_FIELDS, Axis, Joint, RobotModel, coupling_from_mapping

_TOP_KEYS = (
    "name",
    "convention",
    "length_unit",
    "angle_unit",
    "joints",
    "axes",
    "coupling",
    "tool",
    "base",
    "source",
    "notes",
    "identification",
    "assumed",
    "tolerances",
)
_LENGTH_FIELDS = {"a", "d"}


def builtin_robot_names() -> list[str]:
    """Names of the robots shipped in ``wirecal/library`` (``robot-*.yaml``)."""
    return builtin_names("robot")


def resolve_robot(spec: str | os.PathLike[str]) -> Path:
    """A file path, or the path of a built-in robot named ``spec``."""
    return resolve_builtin(spec, "robot")


def load_robot(spec: str | os.PathLike[str]) -> RobotModel:
    """Load a robot from a YAML path or a built-in name (``se4300``, ``ur5``, …)."""
    path = resolve_robot(spec)
    return robot_from_dict(read_yaml(path), str(path))


def robot_from_dict(data: Any, file: str = "<robot>") -> RobotModel:
    """Build a :class:`RobotModel` from the parsed YAML mapping (units converted to SI)."""
    top = Fields(data, file)
    for key in top.unknown(_TOP_KEYS):
        raise top.error(key, f"unknown field; expected one of {', '.join(_TOP_KEYS)}")
    lu = top.require("length_unit", "'mm' or 'm'")
    au = top.require("angle_unit", "'deg' or 'rad'")
    length_factor(lu, f"{file}: field 'length_unit'")
    angle_factor(au, f"{file}: field 'angle_unit'")
    convention = top.choice("convention", ("dh", "mdh"))
    name = top.string("name", Path(file).stem)
    joints = []
    for jf in top.items("joints"):
        for key in jf.unknown((*JOINT_FIELDS, "name", "kind")):
            raise jf.error(
                key, f"unknown joint field; expected {', '.join(JOINT_FIELDS)}, name, kind"
            )
        values = {
            f: to_si(jf.number(f, 0.0 if f == "beta" else None), lu if f in _LENGTH_FIELDS else au)
            for f in JOINT_FIELDS
        }
        kind = jf.choice("kind", ("revolute", "prismatic"), "revolute")
        joints.append(Joint(name=jf.string("name", f"j{len(joints) + 1}"), kind=kind, **values))
    if not joints:
        raise top.error("joints", "expected at least one joint")

    axes = []
    for k, af_ in enumerate(top.items("axes", required=False)):
        aname = af_.string("name", f"q{k + 1}")
        limits = (-math.inf, math.inf)
        if af_.has("limits"):
            lo, hi = af_.vector("limits", 2, allow_inf=True)
            if lo > hi:
                raise af_.error("limits", f"expected [lo, hi] with lo <= hi, got [{lo}, {hi}]")
            limits = (lo, hi)
        axes.append((aname, limits))
    if not axes:
        axes = [(j.name, (-math.inf, math.inf)) for j in joints]
    axis_names = [a for a, _ in axes]
    if len(set(axis_names)) != len(axis_names):
        raise top.error("axes", f"axis names must be unique, got {axis_names}")

    coupling: tuple[tuple[float, ...], ...] = ()
    if top.has("coupling"):
        rows = top.get("coupling")
        if not isinstance(rows, list) or len(rows) != len(joints):
            got = len(rows) if isinstance(rows, list) else type(rows).__name__
            raise top.error("coupling", f"expected one row per joint ({len(joints)}), got {got}")
        mapping = []
        for i, row in enumerate(rows):
            rf = Fields(row or {}, file, f"coupling[{i}]")
            mapping.append({str(ax): rf.number(str(ax)) for ax in rf.data})
        try:
            coupling = coupling_from_mapping([j.name for j in joints], axis_names, mapping)
        except ModelError as exc:
            raise top.error("coupling", str(exc)) from None

    axis_objs = []
    for (aname, (lo, hi)), col in zip(axes, _axis_kinds(joints, coupling, len(axes)), strict=True):
        unit = lu if col == "prismatic" else au
        axis_objs.append(Axis(aname, (to_si(lo, unit), to_si(hi, unit))))
    tool = [to_si(v, lu) for v in top.vector("tool", 3, [0.0, 0.0, 0.0])]
    b = top.vector("base", 6, [0.0] * 6)
    base = [*(to_si(v, lu) for v in b[:3]), *(to_si(v, au) for v in b[3:])]
    meta = {k: top.get(k) for k in ("notes", "identification", "assumed") if top.has(k)}
    try:
        robot = RobotModel(
            name=name,
            convention=convention,
            joints=tuple(joints),
            axes=tuple(axis_objs),
            coupling=coupling,
            base=tuple(base),
            tool=tuple(tool),
            source=top.string("source", ""),
            metadata=meta,
        )
    except ModelError as exc:
        raise FileFormatError(f"{file}: {exc}") from None
    return robot_with_tolerances(robot, top.get("tolerances"), lu, au, file)


def _axis_kinds(joints: list[Joint], coupling: tuple, n_axes: int) -> list[str]:
    if not coupling:
        return [j.kind for j in joints][:n_axes] + ["revolute"] * max(0, n_axes - len(joints))
    kinds = []
    for k in range(n_axes):
        drives = [j.kind for j, row in zip(joints, coupling, strict=True) if row[k] != 0]
        kinds.append("prismatic" if "prismatic" in drives else "revolute")
    return kinds


def _num(x: float, digits: int = 12) -> float | int:
    r = round(float(x), digits)
    return 0.0 if r == 0 else r


def robot_to_dict(
    robot: RobotModel, length_unit: str = "mm", angle_unit: str = "deg", *, exact: bool = True
) -> dict[str, Any]:
    """The YAML mapping of ``robot`` in the given units (SI values converted)."""
    length_factor(length_unit)
    angle_factor(angle_unit)
    lu, au = length_unit, angle_unit

    def conv(value: float, unit: str) -> float:
        v = from_si(value, unit)
        return float(v) if exact else _num(v)

    joints = []
    for j in robot.joints:
        row: dict[str, Any] = {"name": j.name}
        for f in JOINT_FIELDS:
            value = getattr(j, f)
            if f == "beta" and value == 0.0:
                continue
            row[f] = conv(value, lu if f in _LENGTH_FIELDS else au)
        if j.kind != "revolute":
            row["kind"] = j.kind
        joints.append(row)
    kinds = _axis_kinds(list(robot.joints), robot.coupling, robot.n_axes)
    axes = []
    for ax, kind in zip(robot.axes, kinds, strict=True):
        unit = lu if kind == "prismatic" else au
        entry: dict[str, Any] = {"name": ax.name}
        if math.isfinite(ax.limits[0]) or math.isfinite(ax.limits[1]):
            entry["limits"] = [conv(ax.limits[0], unit), conv(ax.limits[1], unit)]
        axes.append(entry)
    coupling = [
        {robot.axes[k].name: float(c) for k, c in enumerate(row) if c != 0.0}
        for row in robot.coupling
    ]
    out: dict[str, Any] = {"name": robot.name}
    if robot.source:
        out["source"] = robot.source
    out.update(
        convention=robot.convention,
        length_unit=length_unit,
        angle_unit=angle_unit,
        joints=joints,
        axes=axes,
        coupling=coupling,
        tool=[conv(v, lu) for v in robot.tool],
        base=[*(conv(v, lu) for v in robot.base[:3]), *(conv(v, au) for v in robot.base[3:])],
    )
    if robot.tolerances:
        out["tolerances"] = tolerances_to_dict(robot, lu, au)
    for key in ("assumed", "notes", "identification"):
        if key in robot.metadata:
            out[key] = robot.metadata[key]
    return out


def dump_robot(robot: RobotModel, length_unit: str = "mm", angle_unit: str = "deg") -> str:
    """YAML text of ``robot`` (values written with full float precision)."""
    return dump_yaml(robot_to_dict(robot, length_unit, angle_unit))


def save_robot(
    robot: RobotModel,
    path: str | os.PathLike[str],
    length_unit: str = "mm",
    angle_unit: str = "deg",
) -> None:
    """Write ``robot`` to ``path`` atomically."""
    atomic_write_text(path, dump_robot(robot, length_unit, angle_unit))
