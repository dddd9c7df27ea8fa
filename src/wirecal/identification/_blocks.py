"""Residual-model Jacobians assembled pose block by pose block.

A 200,000-pose position fit needs 23 of the robot's 39 parameter columns: the full
(n, 3, 39) parameter Jacobian, its concatenation with the frame columns and the column
selection were three copies of ~200 MB each, built on every Jacobian evaluation. Here the
robot's Jacobian of one block of poses at a time (small enough to stay in cache) is written
straight into the rows and columns of the output that need it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from wirecal.kinematics import RobotModel, parameter_jacobian

Array = NDArray[np.float64]

#: Poses per block (the FK chain of 4096 poses, ~2 MB, stays in a 2-core Xeon's cache).
BLOCK = 4096


def robot_columns_into(
    out: Array,
    robot: RobotModel,
    q: Array,
    params: Array,
    robot_cols: NDArray[np.intp],
    out_cols: NDArray[np.intp],
    sign: float = 1.0,
) -> None:
    """``out[:, :, out_cols] = sign · parameter_jacobian(robot, q, params)[:, :, robot_cols]``,
    one block of poses at a time; ``out`` has shape (n_poses, 3, k)."""
    if robot_cols.size == 0:
        return
    for start in range(0, q.shape[0], BLOCK):
        stop = min(start + BLOCK, q.shape[0])
        jac = parameter_jacobian(robot, q[start:stop], params)
        block = jac[:, :, robot_cols]
        if sign != 1.0:
            block *= sign
        out[start:stop, :, out_cols] = block
