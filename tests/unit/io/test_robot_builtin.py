"""The built-in robots: all load by name, name their source, declare their limits."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest
import yaml

from wirecal.io import builtin_robot_names, load_robot

EXPECTED = {"se4300": 4, "ur5": 6, "ur10": 6, "abb-irb120": 6, "puma560": 6}


def test_the_five_built_in_robots_are_shipped() -> None:
    assert set(EXPECTED) <= set(builtin_robot_names())


@pytest.mark.parametrize(("name", "n_axes"), EXPECTED.items())
def test_built_in_robot_loads_by_name_and_names_its_source(name: str, n_axes: int) -> None:
    robot = load_robot(name)
    assert robot.name == name
    assert robot.n_axes == n_axes
    assert len(robot.source) > 20
    assert np.all(np.isfinite(robot.limits))
    raw = yaml.safe_load(
        (resources.files("wirecal.library") / f"robot-{name}.yaml").read_text(encoding="utf-8")
    )
    assert (raw["length_unit"], raw["angle_unit"]) == ("mm", "deg")
    assert raw["convention"] in ("dh", "mdh")


@pytest.mark.parametrize("name", ["ur5", "ur10"])
def test_universal_robots_axes_are_q1_to_q6_with_plus_minus_360_degrees(name: str) -> None:
    robot = load_robot(name)
    assert robot.axis_names == ("q1", "q2", "q3", "q4", "q5", "q6")
    np.testing.assert_allclose(np.rad2deg(robot.limits), [[-360, 360]] * 6, atol=1e-12)  # deg


def test_values_chosen_by_wirecal_are_marked_as_assumed() -> None:
    for name in ("se4300", "abb-irb120", "puma560"):
        assert "assumed" in load_robot(name).metadata, name
