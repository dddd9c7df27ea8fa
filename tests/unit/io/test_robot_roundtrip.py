"""Robot files: a robot written to YAML and read back is the same robot (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from wirecal.io import (
    builtin_robot_names,
    dump_robot,
    load_robot,
    robot_from_dict,
    robot_to_dict,
    save_robot,
)
from wirecal.kinematics import Axis, Joint, RobotModel

_LENGTH = st.floats(-2.0, 2.0, allow_nan=False, allow_subnormal=False)
_ANGLE = st.floats(-np.pi, np.pi, allow_nan=False, allow_subnormal=False)


@st.composite
def robots(draw) -> RobotModel:
    """Random serial robots [SI]: DH/MDH, β, prismatic joints, limits (some unlimited),
    a passive coupled joint, base, tool."""
    n = draw(st.integers(1, 7))
    joints = tuple(
        Joint(
            draw(st.sampled_from(["waist", "j", "link-2", "wrist 3"])) + str(i),
            a=draw(_LENGTH),
            d=draw(_LENGTH),
            alpha=draw(_ANGLE),
            theta=draw(_ANGLE),
            beta=draw(st.one_of(st.just(0.0), _ANGLE)),
            kind=draw(st.sampled_from(["revolute", "revolute", "prismatic"])),
        )
        for i in range(n)
    )
    axes = []
    for i in range(n):
        # unlimited, or both limits finite (one-sided limits: tested below)
        if draw(st.booleans()):
            axes.append(Axis(f"q{i + 1}"))
        else:
            lo, hi = sorted((draw(_ANGLE), draw(st.floats(0.0, 4.0))))
            axes.append(Axis(f"q{i + 1}", (lo, hi)))
    coupling = np.eye(n)
    if n >= 3 and draw(st.booleans()):
        coupling[-1, :] = 0.0
        coupling[-1, 1] = coupling[-1, 2] = -1.0
    return RobotModel(
        name=draw(st.sampled_from(["arm", "se4300-calibrated", "r2"])),
        convention=draw(st.sampled_from(["dh", "mdh"])),
        joints=joints,
        axes=tuple(axes),
        coupling=tuple(map(tuple, coupling)),
        base=tuple(draw(_LENGTH) for _ in range(3)) + tuple(draw(_ANGLE) for _ in range(3)),
        tool=tuple(draw(_LENGTH) for _ in range(3)),
        source=draw(st.sampled_from(["", "Table 3"])),
    )


def _numbers(robot: RobotModel) -> np.ndarray:
    return np.concatenate([robot.parameter_vector(), robot.limits.ravel()])


@settings(max_examples=80, deadline=None)
@given(robot=robots())
def test_robot_written_in_metres_and_radians_reads_back_identical(robot: RobotModel) -> None:
    back = robot_from_dict(yaml.safe_load(dump_robot(robot, "m", "rad")), "r.yaml")
    assert back == robot


@settings(max_examples=80, deadline=None)
@given(robot=robots())
def test_robot_written_in_mm_and_degrees_reads_back_equal_to_rounding(robot: RobotModel) -> None:
    """Everything but the numbers is identical; the numbers differ by at most the rounding
    of the unit conversion (x·1000·0.001 or x·(180/π)·(π/180) is not always x in floats)."""
    back = robot_from_dict(yaml.safe_load(dump_robot(robot, "mm", "deg")), "r.yaml")
    same_numbers = back.with_parameter_vector(robot.parameter_vector()).replace(axes=robot.axes)
    assert same_numbers == robot
    assert back.axis_names == robot.axis_names
    np.testing.assert_allclose(_numbers(back), _numbers(robot), rtol=1e-15, atol=0)  # unitless


@pytest.mark.parametrize("name", ["se4300", "abb-irb120", "ur10"])
def test_builtin_robot_written_in_mm_and_degrees_reads_back_identical(name: str) -> None:
    robot = load_robot(name)
    assert robot_from_dict(yaml.safe_load(dump_robot(robot)), "r.yaml") == robot


def test_a_length_of_9_mm_survives_the_mm_round_trip_exactly() -> None:
    robot = RobotModel("r", "dh", (Joint("j1", a=0.009, d=0.0, alpha=0.0, theta=0.0),))
    back = robot_from_dict(yaml.safe_load(dump_robot(robot, "mm", "deg")), "r.yaml")
    assert back.joints[0].a == 0.009


def test_an_axis_with_a_one_sided_limit_survives_the_round_trip() -> None:
    robot = RobotModel(
        "r",
        "dh",
        (Joint("j1", 0.0, 0.0, 0.0, 0.0, kind="prismatic"),),
        (Axis("q1", (0.0, np.inf)),),
    )
    assert robot_from_dict(yaml.safe_load(dump_robot(robot, "m", "rad")), "r.yaml") == robot


@pytest.mark.parametrize("name", builtin_robot_names())
def test_builtin_robot_saved_to_a_file_and_loaded_again_keeps_its_kinematics(
    name: str, tmp_path
) -> None:
    robot = load_robot(name)
    path = tmp_path / f"{name}.yaml"
    save_robot(robot, path, "m", "rad")
    assert load_robot(path) == robot
    save_robot(robot, path)  # mm, deg
    back = load_robot(path)
    np.testing.assert_allclose(_numbers(back), _numbers(robot), rtol=1e-15, atol=1e-18)
    assert back.metadata == robot.metadata


def test_written_file_declares_its_units_and_converts_values() -> None:
    robot = load_robot("se4300")
    data = robot_to_dict(robot, "mm", "deg")
    assert (data["length_unit"], data["angle_unit"]) == ("mm", "deg")
    np.testing.assert_allclose(data["joints"][2]["a"], 1300.0, atol=1e-9)  # mm
    np.testing.assert_allclose(data["joints"][2]["theta"], 138.0, atol=1e-9)  # deg
    np.testing.assert_allclose(data["axes"][0]["limits"], [-160.0, 160.0], atol=1e-9)  # deg
    assert data["coupling"][3] == {"q2": -1.0, "q3": -1.0}
    metres = robot_to_dict(robot, "m", "rad")
    np.testing.assert_allclose(metres["joints"][4]["d"], -0.160, atol=1e-15)  # m
