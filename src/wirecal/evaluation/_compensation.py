"""The result of :func:`wirecal.evaluation.compensate`: per-row corrected axis values,
filtered targets, the size of each correction and why a row was refused.

Statuses: ``ok``; the solver's failures ``unreachable`` and ``not_converged``; the
refusals ``joint_limits`` (corrected axis values outside the axis limits) and
``correction_too_large`` (position or orientation correction over its limit).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.kinematics import RobotModel

Array = NDArray[np.float64]
Orientation = Literal["position", "rotation", "yaw"]

#: Default largest position correction |filtered − target| [m].
DEFAULT_MAX_CORRECTION = 0.010
#: Default largest orientation correction [rad] (1°).
DEFAULT_MAX_ANGLE_CORRECTION = math.radians(1.0)
#: Statuses of rows refused by a limit (the solve itself converged).
REFUSED = ("joint_limits", "correction_too_large")


@dataclass(frozen=True)
class Compensation:
    """Corrected axis values and filtered Cartesian targets, one row per target (SI units).

    Attributes
    ----------
    q : ndarray, shape (n_targets, n_axes)
        Corrected axis values, IK of the calibrated model [rad; m for prismatic axes]. Valid
        where ``status == 'ok'``; elsewhere the solver's best iterate.
    q_start : ndarray, shape (n_targets, n_axes)
        The nominal solution the calibrated solve started from.
    targets : ndarray, shape (n_targets, 3) — target TCP positions, base frame [m]
    filtered_positions : ndarray, shape (n_targets, 3)
        ``FK_nominal(q)`` TCP positions, base frame [m].
    filtered_rotations : ndarray, shape (n_targets, 3, 3), or None
        ``FK_nominal(q)`` flange orientations (``orientation == 'rotation'``).
    filtered_yaw : ndarray, shape (n_targets,), or None
        Flange yaw of ``FK_nominal(q)`` about the base z axis [rad] (``orientation ==
        'yaw'``).
    orientation : {'position', 'rotation', 'yaw'}
        What the calibrated solve matched besides the position.
    orientation_given : bool
        Whether the orientation came with the targets (else it is the nominal solution's).
    status : ndarray of str, shape (n_targets,)
        ``ok``, ``unreachable``, ``not_converged`` (the solve failed), ``joint_limits``
        (corrected axis values outside the limits) or ``correction_too_large``.
    position_error : ndarray, shape (n_targets,)
        Remaining TCP position error of the calibrated model at ``q`` [m].
    orientation_error : ndarray, shape (n_targets,)
        Remaining orientation error [rad] (0 for position-only solves).
    ik_status : ndarray of str, shape (n_targets,)
        Status of the calibrated solve alone (``ok``, ``joint_limits``, ``unreachable``,
        ``not_converged``), before the correction limits.
    correction : ndarray, shape (n_targets,)
        Position correction ``|filtered − target|`` [m].
    angle_correction : ndarray, shape (n_targets,)
        Orientation correction: rotation angle from the target orientation (given or the
        nominal solution's) to the filtered one, or the yaw difference [rad]; 0 for
        position-only solves.
    within_limits : ndarray of bool, shape (n_targets,)
        Corrected axis values within the robot's axis limits.
    max_correction, max_angle_correction : float
        The limits applied [m], [rad] (``inf``: no limit).
    plausibility : dict or None
        The calibrated robot's ``identification.plausibility`` block, if it has one.
    """

    q: Array
    q_start: Array
    targets: Array
    filtered_positions: Array
    filtered_rotations: Array | None
    filtered_yaw: Array | None
    orientation: Orientation
    orientation_given: bool
    status: NDArray[np.str_]
    position_error: Array
    orientation_error: Array
    ik_status: NDArray[np.str_]
    correction: Array
    angle_correction: Array
    within_limits: NDArray[np.bool_]
    max_correction: float = DEFAULT_MAX_CORRECTION
    max_angle_correction: float = DEFAULT_MAX_ANGLE_CORRECTION
    plausibility: dict | None = None

    @property
    def ok(self) -> NDArray[np.bool_]:
        """True where the corrected axis values reach the target within the limits."""
        return self.status == "ok"

    @property
    def refused(self) -> NDArray[np.bool_]:
        """True where a limit refused the row (axis limits, correction size)."""
        return np.isin(self.status, REFUSED)

    @property
    def shift(self) -> Array:
        """``filtered_positions − targets``: the Cartesian correction, shape (n, 3) [m]."""
        return self.filtered_positions - self.targets

    @property
    def plausibility_failed(self) -> bool:
        """The calibrated robot carries a plausibility block whose ``ok`` is false."""
        return self.plausibility is not None and self.plausibility.get("ok") is False

    def reason(self, k: int, robot: RobotModel | None = None) -> str:
        """Why row ``k`` has its status, as a phrase (``"ok"`` for good rows); ``robot``
        names the axis and its limits for ``joint_limits`` rows."""
        st = str(self.status[k])
        if st == "correction_too_large":
            c_mm, lim_mm = self.correction[k] * 1e3, self.max_correction * 1e3
            if self.correction[k] > self.max_correction:
                return f"correction {c_mm:.4g} mm exceeds the limit of {lim_mm:g} mm"
            a, lim = np.degrees(self.angle_correction[k]), np.degrees(self.max_angle_correction)
            return f"orientation correction {a:.3g} deg exceeds the limit of {lim:g} deg"
        if st == "joint_limits":
            if robot is not None:
                return _limit_reason(robot, self.q[k])
            return "corrected axis values outside the axis limits"
        if st == "unreachable":
            return "the calibrated model cannot reach the target"
        if st == "not_converged":
            return "the inverse kinematics did not converge"
        return st

    def refusal_message(
        self,
        *,
        source: str | None = None,
        lines: Sequence[int] | None = None,
        labels: Sequence[str] | None = None,
        robot: RobotModel | None = None,
    ) -> str | None:
        """One line naming the first refused row and the count, or None if none is refused.

        ``source`` (the targets file), ``lines`` (its line of each target) and ``labels``
        (e.g. point ids) name the rows; without them rows are named by index. ``robot``
        gives axis names and limits for the axis-limit reason.
        """
        bad = np.flatnonzero(self.refused)
        if bad.size == 0:
            return None

        def name(j: int) -> str:
            return str(lines[j]) if lines is not None else f"targets[{j}]"

        k = int(bad[0])
        target = labels[k] if labels is not None and labels[k] else None
        if target is None:
            target = "x, y, z = " + ", ".join(f"{v * 1e3:.6g}" for v in self.targets[k]) + " mm"
        mixed = len(set(self.status[bad].tolist())) > 1
        items = [name(j) + (f" ({self.status[j]})" if mixed else "") for j in bad[:6]]
        more = f", and {bad.size - 6} more" if bad.size > 6 else ""
        listed = ("lines " if lines is not None else "") + ", ".join(items) + more
        where = f"line {lines[k]}" if lines is not None else f"targets[{k}]"
        head = f"{source}: " if source else ""
        msg = (
            f"{head}{where} (target {target}): {self.reason(k, robot)}; {bad.size} of "
            f"{self.status.size} targets refused ({listed})"
        )
        if self.plausibility_failed:
            summary = " ".join(str(self.plausibility.get("summary") or "").split())  # type: ignore[union-attr]
            msg += "; the calibrated robot failed its plausibility check" + (
                f": {summary}" if summary else ""
            )
        return msg

    def check(
        self,
        *,
        source: str | None = None,
        lines: Sequence[int] | None = None,
        labels: Sequence[str] | None = None,
        robot: RobotModel | None = None,
    ) -> None:
        """Raise :class:`DataError` (:meth:`refusal_message`) if any row was refused."""
        msg = self.refusal_message(source=source, lines=lines, labels=labels, robot=robot)
        if msg is not None:
            raise DataError(msg)


def _limit_reason(robot: RobotModel, q: Array) -> str:
    """Axis-limit reason in the units of the edge (deg for revolute axes, mm otherwise)."""
    lim = robot.limits
    out = np.flatnonzero((q < lim[:, 0] - 1e-9) | (q > lim[:, 1] + 1e-9))
    if out.size == 0:
        return "corrected axis values outside the axis limits"
    a = int(out[0])
    f, unit = (180.0 / np.pi, "deg") if robot.revolute_axes[a] else (1e3, "mm")
    return (
        f"corrected axis {robot.axis_names[a]} = {q[a] * f:.6g} {unit} is outside its limits "
        f"[{lim[a, 0] * f:.6g}, {lim[a, 1] * f:.6g}] {unit}"
    )


def calibration_plausibility(robot: RobotModel) -> dict | None:
    """The ``identification.plausibility`` block of a calibrated robot file, if present."""
    ident = robot.metadata.get("identification")
    block = ident.get("plausibility") if isinstance(ident, dict) else None
    return block if isinstance(block, dict) else None


__all__ = [
    "DEFAULT_MAX_ANGLE_CORRECTION",
    "DEFAULT_MAX_CORRECTION",
    "REFUSED",
    "Compensation",
    "Orientation",
    "calibration_plausibility",
]
