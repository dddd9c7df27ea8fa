"""Joint term ``scale``: gear-ratio / encoder scale error ``jN.scale`` (dimensionless).

``theta_i = theta_i,offset + (1 + s_i) u_i`` for a revolute joint, ``d_i = d_i,offset +
(1 + s_i) u_i`` for a prismatic one, with ``u_i = sum_j C_ij q_j`` the coupled joint
variable. So the change is ``delta = s u``, ``∂delta/∂s = u`` and ``∂delta/∂q_j = s C_ij``.
A scale on a joint that no axis drives has nothing to scale and is refused.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from wirecal._errors import ModelError
from wirecal.kinematics._terms import Array, TermContext, register_term

if TYPE_CHECKING:  # pragma: no cover
    from wirecal.kinematics._model import RobotModel


@dataclass(frozen=True)
class ScaleTerm:
    """``delta = s · u`` on the joint variable (theta or d)."""

    name: str = "scale"
    parameters: tuple[str, ...] = ("scale",)
    units: Mapping[str, str] = field(default_factory=lambda: {"scale": "1"})
    periodic: bool = False

    def check(self, robot: RobotModel, joint: int) -> None:
        if not any(robot.coupling[joint]):
            raise ModelError(
                f"j{joint + 1} ({robot.joints[joint].name}) is fixed (no axis drives it): "
                f"j{joint + 1}.scale would have nothing to scale"
            )

    def effect(
        self, ctx: TermContext, joint: int, values: Array
    ) -> tuple[str, Array, Array, Array]:
        s = float(values[0])
        u = ctx.joint_var[:, joint]
        fld = "d" if ctx.robot.joints[joint].kind == "prismatic" else "theta"
        c_row = np.asarray(ctx.robot.coupling[joint], dtype=float)
        d_axes = np.broadcast_to(s * c_row, (u.shape[0], c_row.size))
        return fld, s * u, u[:, None], d_axes


SCALE = register_term(ScaleTerm())
