"""Standard DH ↔ modified DH (Craig) conversion, and both conventions (with Hayati β, base,
tool, prismatic joints, coupling) against a matrix-by-matrix reference product."""

from __future__ import annotations

import numpy as np
import pytest
from kin_models import random_axes, random_variant, reference_flange, reference_tcp

from wirecal._errors import ModelError
from wirecal.io import load_robot
from wirecal.kinematics import (
    RobotModel,
    dh_from_mdh,
    flange_poses,
    mdh_from_dh,
    tcp_positions,
)


def _with_beta_base_tool(robot: RobotModel, rng: np.random.Generator) -> RobotModel:
    joints = tuple(
        j.__class__(j.name, j.a, j.d, j.alpha, j.theta, float(rng.uniform(-0.05, 0.05)), j.kind)
        for j in robot.joints
    )
    return robot.replace(
        joints=joints, base=(0.1, 0.2, 0.3, 0.05, -0.1, 0.4), tool=(0.02, -0.01, 0.09)
    )


def _arms() -> list[tuple[str, RobotModel]]:
    rng = np.random.default_rng(99)
    out = []
    for name in ("ur5", "puma560"):
        robot = load_robot(name)
        out.append((name, robot))
        out.append((f"{name}-beta", _with_beta_base_tool(robot, rng)))
    return out


ARMS = _arms()


@pytest.mark.parametrize(("name", "robot"), ARMS, ids=[n for n, _ in ARMS])
def test_mdh_from_dh_gives_the_same_flange_and_tcp_poses(name: str, robot: RobotModel) -> None:
    mdh = mdh_from_dh(robot)
    assert mdh.convention == "mdh"
    q = random_axes(robot, 50, np.random.default_rng(1))
    np.testing.assert_allclose(flange_poses(mdh, q), flange_poses(robot, q), atol=1e-12)  # m
    np.testing.assert_allclose(tcp_positions(mdh, q), tcp_positions(robot, q), atol=1e-12)  # m


@pytest.mark.parametrize(("name", "robot"), ARMS, ids=[n for n, _ in ARMS])
def test_dh_from_mdh_of_the_mdh_description_gives_back_the_same_poses(
    name: str, robot: RobotModel
) -> None:
    back = dh_from_mdh(mdh_from_dh(robot))
    assert back.convention == "dh"
    assert back.n_joints == robot.n_joints
    q = random_axes(robot, 50, np.random.default_rng(2))
    np.testing.assert_allclose(flange_poses(back, q), flange_poses(robot, q), atol=1e-12)  # m


def test_mdh_from_dh_moves_a_alpha_beta_one_joint_towards_the_flange() -> None:
    """Regrouping ``Tx(a_i) Rx(α_i) Ry(β_i)`` into MDH joint i+1: for the PUMA 560
    (Corke's α = 90, 0, −90, 90, −90, 0; a = 0, 431.8, 20.3, 0, 0, 0 mm) MDH joint 1 has
    a = α = 0 and joint i+1 carries DH joint i's values. Corke's last joint has a = α = 0, so
    no extra fixed joint is needed."""
    mdh = mdh_from_dh(load_robot("puma560"))
    assert mdh.n_joints == 6
    np.testing.assert_allclose(
        np.rad2deg([j.alpha for j in mdh.joints]), [0, 90, 0, -90, 90, -90], atol=1e-12
    )  # deg
    np.testing.assert_allclose(
        [j.a for j in mdh.joints], [0, 0, 0.4318, 0.0203, 0, 0], atol=1e-15
    )  # m
    np.testing.assert_allclose([j.d for j in mdh.joints], [0, 0, 0.15005, 0.4318, 0, 0])


def test_mdh_from_dh_adds_a_fixed_joint_for_a_trailing_link_offset() -> None:
    """The UR5's last DH row has a = α = 0 but a robot with a6 ≠ 0 needs a fixed trailing
    joint (all-zero coupling row) so that the flange frame is kept."""
    robot = load_robot("ur5")
    last = robot.joints[-1]
    robot = robot.replace(
        joints=(*robot.joints[:-1], last.__class__(last.name, 0.05, last.d, 0.3, 0.0))
    )
    mdh = mdh_from_dh(robot)
    assert mdh.n_joints == 7
    np.testing.assert_allclose(mdh.coupling_matrix[-1], 0.0)
    q = random_axes(robot, 10, np.random.default_rng(8))
    np.testing.assert_allclose(flange_poses(mdh, q), flange_poses(robot, q), atol=1e-12)  # m


def test_modified_dh_robot_converted_to_standard_dh_gives_the_same_poses() -> None:
    rng = np.random.default_rng(5)
    robot = random_variant("mdh", rng, prismatic=1)
    dh = dh_from_mdh(robot)
    q = random_axes(robot, 40, rng)
    np.testing.assert_allclose(flange_poses(dh, q), flange_poses(robot, q), atol=1e-12)  # m
    np.testing.assert_allclose(tcp_positions(dh, q), tcp_positions(robot, q), atol=1e-12)  # m


@pytest.mark.parametrize("convention", ["dh", "mdh"])
@pytest.mark.parametrize("prismatic", [None, 3])
def test_fk_equals_the_design_products_matrix_by_matrix(
    convention: str, prismatic: int | None
) -> None:
    rng = np.random.default_rng(17)
    robot = random_variant(convention, rng, prismatic=prismatic)
    q = random_axes(robot, 8, rng)
    expected = np.stack([reference_flange(robot, qi) for qi in q])
    np.testing.assert_allclose(flange_poses(robot, q), expected, atol=1e-12)  # m
    expected_tcp = np.stack([reference_tcp(robot, qi) for qi in q])
    np.testing.assert_allclose(tcp_positions(robot, q), expected_tcp, atol=1e-12)  # m


def test_se4300_coupled_fk_equals_the_reference_product() -> None:
    robot = load_robot("se4300").replace(tool=(0.1, 0.05, -0.2))
    q = random_axes(robot, 8, np.random.default_rng(4))
    expected = np.stack([reference_tcp(robot, qi) for qi in q])
    np.testing.assert_allclose(tcp_positions(robot, q), expected, atol=1e-12)  # m


def test_converting_a_robot_already_in_the_target_convention_is_an_error() -> None:
    robot = load_robot("ur5")
    with pytest.raises(ModelError, match="already standard DH"):
        dh_from_mdh(robot)
    with pytest.raises(ModelError, match="already modified DH"):
        mdh_from_dh(mdh_from_dh(robot))
