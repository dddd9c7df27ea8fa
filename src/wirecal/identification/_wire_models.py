"""Residual models on raw draw-wire readings.

* :class:`WireModel` (beyond the paper) — every wire's raw readings against the pulley-wrap
  wire model applied to the TCP: ``l = offset + scale·(r φ + √(D² − r²))`` evaluated at
  ``p_rig = rig2base⁻¹ · FK(q)``. The rig placement ``rig.x … rig.rz``, the per-wire
  offsets and, on request, scales, anchors, axes and radii are identified with the robot.
  Missing readings (NaN: a routing of the multiplexed system not taken at that pose) drop
  out row by row. No error propagates through a locate step, which makes it the
  statistically best use of the data.
* :func:`point_distance_model` — the paper's eq. (6)–(7) for the single-wire system S2:
  one wire's readings against its model from the reference point P_o to the TCP; P_o (the
  wire's ``anchor``) and the zero offset are identified with the robot errors.

Parameter names of a wire ``w1``: ``w1.anchor.x|y|z``, ``w1.offset``, ``w1.scale``,
``w1.axis.az|el``, ``w1.radius`` (rig frame, SI).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._models import DH_PATTERNS, ResidualModel, _check_q, _check_sigma
from wirecal.kinematics import ParameterLayout, parameter_jacobian, robot_layout, tcp_positions
from wirecal.measurement import WireRig, rig_jacobians, rig_readings

Array = NDArray[np.float64]


@dataclass(frozen=True)
class WireModel(ResidualModel):
    """Raw readings of a rig's wires vs the wire model at the TCP (module docstring).

    The instrument part of the parameter vector is ``rig.parameter_names`` (``rig.x …``,
    then every wire's fields), evaluated through :func:`wirecal.measurement.rig_jacobians`.
    """

    rig: WireRig | None = None
    readings: Array = field(default_factory=lambda: np.zeros((0, 0)))
    valid: NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))

    @classmethod
    def build(
        cls,
        robot,
        q: ArrayLike,
        readings: ArrayLike,
        rig: WireRig,
        *,
        sigma: float | None = None,
        default_free: Sequence[str] | None = None,
        default_fix: Sequence[str] = (),
        name: str = "wire",
    ) -> WireModel:
        qa = _check_q(robot, q)
        rd = np.asarray(readings, dtype=float)
        if rd.shape != (qa.shape[0], rig.n_wires):
            raise DataError(
                f"{name} model: expected readings with shape ({qa.shape[0]}, {rig.n_wires}) "
                f"(poses × wires of rig {rig.name!r}), got {rd.shape}"
            )
        sigma = _check_sigma(sigma)
        valid = np.isfinite(rd)
        if not valid.any():
            raise DataError(f"{name} model: no readings")
        layout = robot_layout(robot) + ParameterLayout(rig.parameter_names)
        x0 = np.concatenate([robot.parameter_vector(), rig.parameter_values()])
        pose_idx, _ = np.nonzero(valid)
        free = (
            tuple(default_free)
            if default_free is not None
            else (*DH_PATTERNS, "rig.*", *(f"{w.name}.offset" for w in rig.wires))
        )
        return cls(
            robot=robot,
            layout=layout,
            x0=x0,
            q=qa,
            row_pose=pose_idx,
            default_free=free,
            default_fix=tuple(default_fix),
            name=name,
            sigma=sigma,
            rig=rig,
            readings=rd,
            valid=valid,
        )

    def rig_at(self, x: ArrayLike) -> WireRig:
        """The rig with the instrument parameters of ``x``."""
        return self.rig.with_parameters(np.asarray(x, dtype=float)[self.n_robot :])

    def predicted(self, x: ArrayLike) -> Array:
        """Predicted readings, shape (n_poses, n_wires) [m]."""
        tcp = tcp_positions(self.robot, self.q, self.robot_part(x))
        return rig_readings(self.rig_at(x), tcp)

    def residuals(self, x: ArrayLike) -> Array:
        return (self.readings - self.predicted(x))[self.valid]

    def jacobian(self, x: ArrayLike) -> Array:
        xr = self.robot_part(x)
        tcp = tcp_positions(self.robot, self.q, xr)
        _, d_point, d_rig = rig_jacobians(self.rig_at(x), tcp)
        jr = parameter_jacobian(self.robot, self.q, xr)  # (n, 3, p)
        d_robot = np.einsum("nki,nip->nkp", d_point, jr)
        return -np.concatenate([d_robot, d_rig], axis=2)[self.valid]


def point_distance_model(
    robot,
    q: ArrayLike,
    readings: ArrayLike,
    rig: WireRig,
    *,
    sigma: float | None = None,
) -> WireModel:
    """The paper's eq. (6)–(7) on a single-wire rig: P_o (the wire's ``anchor``, in the rig
    frame, which the placement maps into the base frame) and the zero offset are identified
    with the DH errors; the placement itself stays as given.

    ``j1.theta`` is fixed by default: turning the robot about its first axis and P_o with it
    leaves every wire length unchanged except for the small pulley-wrap change of the fixed
    swivel axis, so the data barely see it (condition numbers of 10⁴ and more); fixing it
    defines the azimuth of the base frame. Free it explicitly to see that in the report.
    """
    rd = np.asarray(readings, dtype=float)
    if rd.ndim == 1:
        rd = rd[:, None]
    if rig.n_wires != 1:
        raise DataError(
            f"model 'point-distance' is for a single-wire rig; rig {rig.name!r} has "
            f"{rig.n_wires} wires (use 'wire')"
        )
    wire = rig.wires[0]
    return WireModel.build(
        robot,
        q,
        rd,
        rig,
        sigma=sigma,
        default_free=(*DH_PATTERNS, f"{wire.name}.anchor.*", f"{wire.name}.offset"),
        default_fix=("j1.theta",),
        name="point-distance",
    )
