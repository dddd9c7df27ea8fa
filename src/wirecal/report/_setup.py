"""Geometry of the measurement set-up for the 3D figure, from a result mapping (no plotting).

The result JSON (``wirecal-result/1``) is in mm and degrees; this module converts to SI at its
edge, runs the kinematics and returns the drawing coordinates in mm, all in the world frame
of the robot (``base2world`` of the robot file; identity for most robots).

The optional ``rig`` block of a result::

    rig: {name, placement: [x, y, z, rx, ry, rz],   # rig2base, mm and deg, Trans·Rz·Ry·Rx
          wires: [{name, anchor: [x, y, z], axis: [ux, uy, uz]}]}   # anchor mm, rig frame
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.geometry import transform_from_pose
from wirecal.io import robot_from_dict
from wirecal.kinematics import joint_frames, tcp_positions

Array = NDArray[np.float64]
MM = 1e3


@dataclass(frozen=True)
class SetupGeometry:
    """What the set-up figure draws, in the robot's world frame [mm].

    Attributes
    ----------
    chains : ndarray, shape (n_drawn, n_joints + 2, 3)
        Polyline per drawn pose: base origin, every joint frame origin up to the flange, then
        the TCP [mm].
    drawn : ndarray of int, shape (n_drawn,)
        The calibration poses drawn (0-based indices into ``tcp``).
    tcp : ndarray, shape (n_poses, 3)
        TCP of every calibration pose, nominal robot [mm].
    anchors : ndarray, shape (n_wires, 3)
        Wire anchors (measurement reference points) [mm]; empty without a rig block.
    wire_names : tuple of str
        Names of the wires, in the order of ``anchors``.
    rig_origin : ndarray, shape (3,) or None
        Origin of the rig frame [mm]; ``None`` without a rig block.
    rig_name : str
        Name of the rig ("" without a rig block).
    tracker : ndarray, shape (3,) or None
        Origin of the measurement frame of a point instrument (laser tracker) [mm]: the
        ``rig.x, rig.y, rig.z`` values of a result without a rig block; ``None`` otherwise.
    """

    chains: Array
    drawn: NDArray[np.intp]
    tcp: Array
    anchors: Array
    wire_names: tuple[str, ...]
    rig_origin: Array | None
    rig_name: str
    tracker: Array | None = None


def _numbers(value: Any, n: int, where: str) -> Array:
    ok = isinstance(value, Sequence) and not isinstance(value, str) and len(value) == n
    if ok:
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            ok = False
        else:
            ok = bool(np.all(np.isfinite(arr)))
    if not ok:
        raise DataError(f"{where}: expected {n} finite numbers, got {value!r}")
    return arr


def drawn_pose_indices(n_poses: int, n_drawn: int) -> NDArray[np.intp]:
    """``n_drawn`` poses spread evenly over ``0 … n_poses − 1`` (first and last included)."""
    if n_poses <= 0 or n_drawn <= 0:
        return np.zeros(0, dtype=np.intp)
    k = min(n_drawn, n_poses)
    return np.unique(np.round(np.linspace(0, n_poses - 1, k)).astype(np.intp))


def rig_anchors_in_base(rig: Mapping[str, Any], where: str = "rig") -> tuple[Array, Array]:
    """Anchors of the rig's wires and the rig origin in the robot base frame [mm].

    Parameters
    ----------
    rig : mapping
        The ``rig`` block: ``placement`` rig2base [x, y, z, rx, ry, rz] (mm, deg,
        Trans·Rz·Ry·Rx) and ``wires`` with ``anchor`` [x, y, z] in the rig frame [mm].

    Returns
    -------
    anchors_in_base : ndarray, shape (n_wires, 3) [mm]
    rig_origin_in_base : ndarray, shape (3,) [mm]
    """
    if not isinstance(rig, Mapping):
        raise DataError(f"{where}: expected a mapping, got {type(rig).__name__}")
    p = _numbers(rig.get("placement", [0.0] * 6), 6, f"{where}.placement")
    rig2base = transform_from_pose(np.concatenate([p[:3] / MM, np.deg2rad(p[3:])]))
    wires = rig.get("wires", [])
    if not isinstance(wires, list):
        raise DataError(f"{where}.wires: expected a list, got {type(wires).__name__}")
    anchors_in_rig = np.zeros((len(wires), 3))
    for k, w in enumerate(wires):
        if not isinstance(w, Mapping):
            raise DataError(f"{where}.wires[{k}]: expected a mapping, got {type(w).__name__}")
        anchors_in_rig[k] = _numbers(w.get("anchor"), 3, f"{where}.wires[{k}].anchor")
    anchors = anchors_in_rig @ rig2base[:3, :3].T + rig2base[:3, 3] * MM
    return anchors, rig2base[:3, 3] * MM


def setup_geometry(data: Mapping[str, Any], n_drawn: int = 4) -> SetupGeometry | None:
    """The set-up drawing of a result mapping, or ``None`` when it has no robot or poses.

    Parameters
    ----------
    data : mapping
        A ``wirecal-result/1`` mapping with ``nominal_robot`` (robot file mapping) and
        ``calibration_axes_deg`` (n_poses, n_axes) [deg, or mm for prismatic axes];
        optionally ``rig`` (see the module docstring).
    n_drawn : int
        How many calibration poses to draw as robot polylines.

    Raises
    ------
    DataError
        A malformed robot, axis array or rig block (the message names the field).
    """
    robot_map = data.get("nominal_robot")
    q_deg = data.get("calibration_axes_deg")
    if robot_map is None or q_deg is None:
        return None
    robot = robot_from_dict(robot_map, "nominal_robot")
    try:
        q_arr = np.array(q_deg, dtype=float)
    except (TypeError, ValueError):
        raise DataError("calibration_axes_deg: expected a table of numbers") from None
    if q_arr.ndim != 2 or q_arr.shape[1] != robot.n_axes or q_arr.shape[0] == 0:
        raise DataError(
            f"calibration_axes_deg: expected shape (n_poses, {robot.n_axes}), got {q_arr.shape}"
        )
    # the JSON gives revolute axes in deg and prismatic axes in mm (calibration_axes_units)
    units = data.get("calibration_axes_units")
    if isinstance(units, list) and len(units) == robot.n_axes:
        in_deg = np.array([u == "deg" for u in units])
    else:
        in_deg = np.asarray(robot.revolute_axes, dtype=bool)
    q = q_arr * np.where(in_deg, math.pi / 180.0, 1.0 / MM)
    drawn = drawn_pose_indices(q.shape[0], n_drawn)
    frames = joint_frames(robot, q[drawn])
    tcp = tcp_positions(robot, q) * MM
    chains = np.concatenate([frames[:, :, :3, 3] * MM, tcp[drawn, None, :]], axis=1)

    anchors = np.zeros((0, 3))
    names: tuple[str, ...] = ()
    origin = None
    rig_name = ""
    tracker = None
    base2world = transform_from_pose(np.asarray(robot.base, dtype=float))
    rig = data.get("rig")
    if rig is None:
        frame = _tracker_origin(data.get("parameters"))
        if frame is not None:
            tracker = base2world[:3, :3] @ frame + base2world[:3, 3] * MM
    elif isinstance(rig, Mapping) and rig.get("kind") == "ballbar":  # one bar: pivot to TCP
        pivot = _numbers(rig.get("pivot"), 3, "rig.pivot")  # base frame [mm]
        origin = base2world[:3, :3] @ pivot + base2world[:3, 3] * MM
        anchors = origin[None, :]
        names = (str(rig.get("reading", "bar")),)
        rig_name = str(rig.get("name", ""))
    else:
        anchors_b, origin_b = rig_anchors_in_base(rig)
        anchors = anchors_b @ base2world[:3, :3].T + base2world[:3, 3] * MM
        origin = base2world[:3, :3] @ origin_b + base2world[:3, 3] * MM
        names = tuple(str(w.get("name", f"w{k + 1}")) for k, w in enumerate(rig["wires"]))
        rig_name = str(rig.get("name", ""))
    return SetupGeometry(chains, drawn, tcp, anchors, names, origin, rig_name, tracker)


def _tracker_origin(params: Any) -> Array | None:
    """``rig.x, rig.y, rig.z`` [mm] of the ``parameters`` list (the measurement frame of a
    point instrument in the base frame), or ``None`` when the result has no such frame."""
    if not isinstance(params, list):
        return None
    values = {
        p.get("name"): p.get("value") for p in params if isinstance(p, Mapping) and "name" in p
    }
    xyz = [values.get(f"rig.{c}") for c in "xyz"]
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in xyz):
        return None
    return np.array(xyz, dtype=float)
