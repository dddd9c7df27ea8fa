"""Analytic parameter and axis Jacobians against central finite differences of the FK.

Relative error, elementwise: |J − J_fd| / max(|J_fd|, 1e-3) with J in m/m, m/rad or
rad/unit, i.e. a floor of 1 mm (1 mrad) per unit so that entries that are zero up to FD
round-off (≈ 1e-10) do not divide by zero. Bound: 1e-6.
"""

from __future__ import annotations

import numpy as np
import pytest
from kin_models import (
    builtin_robots,
    fd_axis_jacobian,
    fd_parameter_jacobian,
    max_relative_error,
    random_axes,
    random_variant,
)

from wirecal.kinematics import (
    RobotModel,
    axis_jacobian,
    mdh_from_dh,
    parameter_jacobian,
    robot_parameter_names,
)

TOLERANCE = 1e-6


def _models() -> list[tuple[str, RobotModel]]:
    rng = np.random.default_rng(20240501)
    out: list[tuple[str, RobotModel]] = []
    for robot in builtin_robots():
        out.append((robot.name, robot))
        # the same arm with a general base and tool, and in modified DH
        placed = robot.replace(base=(0.5, -0.3, 0.8, 0.1, -0.2, 0.7), tool=(0.03, 0.05, 0.15))
        out.append((f"{robot.name}-placed", placed))
        out.append((f"{robot.name}-mdh", mdh_from_dh(placed)))
    for conv in ("dh", "mdh"):
        out.append((f"{conv}-hayati", random_variant(conv, rng)))
        out.append((f"{conv}-prismatic", random_variant(conv, rng, prismatic=2)))
    return out


MODELS = _models()
IDS = [name for name, _ in MODELS]


@pytest.mark.parametrize("orientation", [False, True], ids=["position", "pose"])
@pytest.mark.parametrize(("name", "robot"), MODELS, ids=IDS)
def test_parameter_jacobian_matches_central_differences(
    name: str, robot: RobotModel, orientation: bool
) -> None:
    rng = np.random.default_rng(7)
    q = random_axes(robot, 6, rng)
    jac = parameter_jacobian(robot, q, orientation=orientation)
    fd = fd_parameter_jacobian(robot, q, orientation=orientation)
    assert jac.shape == (6, 6 if orientation else 3, len(robot_parameter_names(robot)))
    assert max_relative_error(jac, fd) <= TOLERANCE


@pytest.mark.parametrize("orientation", [False, True], ids=["position", "pose"])
@pytest.mark.parametrize(("name", "robot"), MODELS, ids=IDS)
def test_axis_jacobian_matches_central_differences(
    name: str, robot: RobotModel, orientation: bool
) -> None:
    rng = np.random.default_rng(11)
    q = random_axes(robot, 6, rng)
    jac = axis_jacobian(robot, q, orientation=orientation)
    fd = fd_axis_jacobian(robot, q, orientation=orientation)
    assert jac.shape == (6, 6 if orientation else 3, robot.n_axes)
    assert max_relative_error(jac, fd) <= TOLERANCE


def test_parameter_jacobian_at_a_perturbed_parameter_vector_matches_differences() -> None:
    """``params=`` (the identification path) is differentiated at that vector, not at the
    robot's own values."""
    rng = np.random.default_rng(3)
    robot = random_variant("dh", rng, prismatic=4)
    perturbed = robot.parameter_vector() + rng.normal(0.0, 0.01, robot.parameter_vector().size)
    q = random_axes(robot, 4, rng)
    jac = parameter_jacobian(robot, q, perturbed)
    fd = fd_parameter_jacobian(robot.with_parameter_vector(perturbed), q)
    assert max_relative_error(jac, fd) <= TOLERANCE


def test_se4300_axis_jacobian_includes_the_passive_joint_coupling() -> None:
    """q2 moves joints 2 and 4 (θ4 = θ4,o − q2 − q3): with the coupling, the flange stays
    horizontal, so the axis Jacobian has no angular rate about horizontal axes for q2, q3."""
    robot = next(r for r in builtin_robots() if r.name == "se4300")
    q = random_axes(robot, 5, np.random.default_rng(5))
    jac = axis_jacobian(robot, q, orientation=True)
    np.testing.assert_allclose(jac[:, 3:5, 1:3], 0.0, atol=1e-12)  # rad per rad
    assert max_relative_error(jac, fd_axis_jacobian(robot, q, orientation=True)) <= TOLERANCE
