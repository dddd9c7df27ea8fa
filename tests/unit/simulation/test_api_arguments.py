"""Issue 13.10 for the simulation API: wrong types and NaN/inf arguments are WirecalError
subclasses (DataError) naming the argument, never a raw TypeError/AttributeError or a NaN
result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wirecal._errors import DataError, WirecalError
from wirecal.io import load_rig, load_robot
from wirecal.simulation import (
    axis_ranges,
    draw_errors,
    paper_rigs,
    paper_scenario,
    paper_true_se4300,
    random_poses,
    robot_with_errors,
    robot_with_values,
    run_system,
    simulate_tracker_data,
    simulate_wire_data,
    study,
)

ROBOT = load_robot("se4300")
RIG = load_rig("paper-3wire")
Q = np.zeros((3, ROBOT.n_axes))
RNG = np.random.default_rng(0)
NAN = math.nan


def _q_nan():
    q = Q.copy()
    q[1, 2] = NAN
    return q


CASES = [
    (lambda: simulate_wire_data("se4300", RIG, Q), r"true_robot: expected a RobotModel"),
    (lambda: simulate_wire_data(ROBOT, "paper-3wire", Q), r"true_rig: expected a WireRig"),
    (lambda: simulate_wire_data(ROBOT, RIG, _q_nan()), r"q_cal: pose 1: expected finite"),
    (lambda: simulate_wire_data(ROBOT, RIG, np.zeros((3, 2))), r"q_cal: expected shape"),
    (lambda: simulate_wire_data(ROBOT, RIG, Q, repeats=2.5), r"repeats: expected an integer"),
    (lambda: simulate_wire_data(ROBOT, RIG, Q, repeatability=NAN), r"repeatability: expected a"),
    (lambda: simulate_wire_data(ROBOT, RIG, Q, noise=0.1), r"noise: expected a WireNoise"),
    (lambda: simulate_wire_data(ROBOT, RIG, Q, rng=5), r"rng: expected a numpy.random.Gen"),
    (lambda: simulate_tracker_data(ROBOT, Q, sigma=NAN), r"sigma: expected a finite number"),
    (lambda: simulate_tracker_data(ROBOT, Q, sigma=-1e-3), r"sigma: expected a number >= 0"),
    (
        lambda: simulate_tracker_data(ROBOT, Q, tracker2base=[0, 0, NAN, 0, 0, 0]),
        r"tracker2base: expected 6 finite numbers",
    ),
    (lambda: simulate_tracker_data(ROBOT, Q, q_val="x"), r"q_val: expected"),
    (lambda: random_poses(ROBOT, -1), r"n: expected an integer >= 0"),
    (lambda: random_poses(ROBOT, 3.5), r"n: expected an integer"),
    (lambda: random_poses(ROBOT, 3, ranges=[[0, NAN]] * 4), r"ranges: expected finite"),
    (lambda: axis_ranges(ROBOT, NAN), r"fraction: expected a finite number"),
    (lambda: axis_ranges("se4300"), r"robot: expected a RobotModel"),
    (lambda: draw_errors(ROBOT, NAN, 0.0, RNG), r"sigma_length: expected a finite"),
    (lambda: draw_errors(ROBOT, 1e-3, math.inf, RNG), r"sigma_angle: expected a finite"),
    (lambda: draw_errors(ROBOT, 1e-3, 0.0, RNG, patterns="j*.a"), r"patterns: expected a list"),
    (lambda: robot_with_errors(ROBOT, {"j2.a": NAN}), r"errors\['j2.a'\]: expected a finite"),
    (lambda: robot_with_errors(ROBOT, [("j2.a", 1e-3)]), r"errors: expected a mapping"),
    (lambda: robot_with_values(ROBOT, {"j2.a": "1"}), r"values\['j2.a'\]: expected a finite"),
    (lambda: paper_true_se4300(load_robot("ur5")), r"nominal: expected the SE4300"),
    (lambda: paper_rigs(radius=NAN), r"radius: expected a finite number"),
    (lambda: paper_scenario(ROBOT, n_cal=0), r"n_cal: expected an integer >= 1"),
    (lambda: paper_scenario(ROBOT, repeatability=NAN), r"repeatability: expected a finite"),
    (lambda: paper_scenario(ROBOT, rigs={"paper-1d": RIG}), r"rigs: expected the scenario's"),
    (lambda: study("scenario", [1, 2]), r"scn: expected a PaperScenario"),
    (lambda: run_system(None, "S1", "paper-3wire", "wire", RNG), r"scn: expected a Paper"),
]


@pytest.mark.parametrize(("call", "message"), CASES)
def test_bad_arguments_raise_wirecal_errors_naming_the_argument(call, message):
    with pytest.raises(DataError, match=message) as info:
        call()
    assert isinstance(info.value, WirecalError)


def test_good_arguments_still_simulate():
    data = simulate_tracker_data(ROBOT, Q, repeats=2, rng=np.random.default_rng(1))
    assert data.points.shape == (6, 3) and np.all(np.isfinite(data.points))
