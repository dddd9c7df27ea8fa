"""Issue 13.10 for the evaluation layer: NaN/inf, wrong types and wrong shapes given to the
public functions raise a DataError (a WirecalError) that names the argument, never a raw
TypeError/IndexError and never a NaN result."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, WirecalError
from wirecal.evaluation import (
    check_cycles,
    check_single_axis_sweep,
    cycle_program,
    distance_characteristics,
    distance_errors,
    error_stats,
    iso_cube,
    pair_indices,
    pose_accuracy,
    pose_repeatability,
    position_errors,
    predicted_rms_error,
    register_by_axes,
    validate,
)
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions

SE = load_robot("se4300")
Q = np.radians([[10.0, 20.0, -40.0, 0.0], [-30.0, 5.0, -20.0, 0.0], [40.0, 10.0, -30.0, 0.0]])
P = tcp_positions(SE, Q)
CYCLES = np.zeros((2, 3))  # one pose, two cycles

# Values that are not arrays of finite numbers, with the phrase the message must hold.
NOT_NUMBERS = [
    ("abc", "expected numbers.*, got the string 'abc'"),
    (None, "expected numbers.*, got None"),
    ([["a", "b", "c"]], "expected numbers.*, got text"),
    ([[1.0, None, 3.0]], "expected numbers.*, got values of type NoneType, float"),
    ([[1.0, 2.0, 3.0], [1.0, 2.0]], "expected numbers.*, got a list of unequal rows"),
    ([[1j, 0.0, 0.0]], "expected numbers.*, got complex numbers"),
    ([[True, False, True]], "expected numbers.*, got booleans"),
]


def _raises(message, call, *args, **kwargs):
    with pytest.raises(DataError, match=message) as err:
        call(*args, **kwargs)
    assert isinstance(err.value, WirecalError) and "\n" not in str(err.value)


@pytest.mark.parametrize(("value", "message"), NOT_NUMBERS)
def test_statistics_refuse_what_is_not_numbers(value, message):
    _raises(f"errors: {message}", error_stats, value)
    _raises(f"model: {message}", position_errors, value, P[:1])
    _raises(f"measured: {message}", distance_errors, P, value)


@pytest.mark.parametrize(("value", "message"), NOT_NUMBERS)
def test_iso9283_metrics_refuse_what_is_not_numbers(value, message):
    if value is None or isinstance(value, str):
        # a bare None / text is not a pose list at all
        _raises("attained: expected an array of shape", pose_repeatability, value)
    else:
        _raises(f"attained pose 1: {message}", pose_repeatability, value)
    _raises("commanded", pose_accuracy, value, CYCLES)
    _raises("commanded_1", distance_characteristics, value, [1, 0, 0], CYCLES, CYCLES + 1)


@pytest.mark.parametrize(("value", "message"), NOT_NUMBERS)
def test_validation_and_registration_refuse_what_is_not_numbers(value, message):
    _raises(f"q: {message}", validate, SE, SE, value, P)
    _raises(f"measured: {message}", validate, SE, SE, Q, value)
    if value is not None:  # None: no frame given, each model best-fit
        transform = message.replace("expected numbers.*", "expected a 4x4 transform")
        _raises(f"measured2base: {transform}", validate, SE, SE, Q, P, measured2base=value)
    _raises(f"sweep of axis q1: axis values: {message}", register_by_axes, SE, value, P, Q, P)
    _raises(f"jacobian: {message}", predicted_rms_error, value, np.eye(2), P)


def test_non_finite_values_are_named_by_index():
    _raises(r"errors: entry 1 is not finite: nan", error_stats, [1.0, np.nan, 2.0])
    _raises(r"model: row 0 is not finite", position_errors, [[np.inf, 0, 0]], P[:1])
    _raises(r"measured: row 2 is not finite", distance_errors, P, np.vstack([P[:2], [np.nan] * 3]))
    _raises(
        r"attained pose 1, cycle 2: not finite", pose_repeatability, [[0, 0, 0], [np.inf, 0, 0]]
    )
    _raises(r"commanded pose 1: not finite", pose_accuracy, [np.nan, 0, 0], CYCLES)
    _raises(r"q: row 1 is not finite", validate, SE, SE, np.vstack([Q[:1], [np.nan] * 4, Q[2:]]), P)
    _raises(
        r"measured2base: row 0 is not finite",
        validate,
        SE,
        SE,
        Q,
        P,
        measured2base=np.full((4, 4), np.inf),
    )
    _raises(
        r"covariance: row 0 is not finite",
        predicted_rms_error,
        np.zeros((3, 3, 2)),
        [[np.nan, 0], [0, 1]],
        P,
    )


def test_wrong_shapes_name_the_expected_shape():
    _raises(r"errors: expected shape \(n,\), got shape \(2, 2\)", error_stats, np.zeros((2, 2)))
    _raises(
        r"model: expected shape \(n_points, 3\), got shape \(3,\)",
        position_errors,
        [1, 2, 3],
        P[:1],
    )
    _raises(r"measured: expected shape \(n_poses, 3\)", validate, SE, SE, Q, P[:, :2])
    _raises(r"measured: expected 3 points \(one per row of q\), got 2", validate, SE, SE, Q, P[:2])
    _raises(
        r"measured2base: expected a 4x4 transform, got shape \(3, 3\)",
        validate,
        SE,
        SE,
        Q,
        P,
        measured2base=np.eye(3),
    )
    _raises(
        "measured2base: expected a rigid 4x4 transform",
        validate,
        SE,
        SE,
        Q,
        P,
        measured2base=2 * np.eye(4),
    )
    # a 3x4 matrix of ones is no transform (issue 11.5): refused, not read as [R | t]
    _raises(
        r"measured2base: expected a 4x4 transform, got shape \(3, 4\)",
        validate,
        SE,
        SE,
        Q,
        P,
        measured2base=np.ones((3, 4)),
    )
    _raises(
        r"jacobian: expected shape \(n_poses, 3, r\)",
        predicted_rms_error,
        np.zeros((3, 2)),
        np.eye(2),
        P,
    )
    _raises(
        r"covariance: expected shape \(2, 2\), got shape \(3, 3\)",
        predicted_rms_error,
        np.zeros((3, 3, 2)),
        np.eye(3),
        P,
    )
    _raises(
        r"points: expected shape \(3, 3\), got shape \(2, 3\)",
        predicted_rms_error,
        np.zeros((3, 3, 2)),
        np.eye(2),
        P[:2],
    )


def test_wrong_types_of_the_other_arguments():
    _raises("nominal: expected a RobotModel, got the string 'se4300'", validate, "se4300", SE, Q, P)
    _raises("calibrated: expected a RobotModel, got None", validate, SE, None, Q, P)
    _raises("pairs: expected 'consecutive' or 'all', got 3", validate, SE, SE, Q, P, pairs=3)
    _raises("pairs: expected 'consecutive' or 'all', got None", distance_errors, P, P, None)
    _raises("n_points: expected a whole number, got 2.5", pair_indices, 2.5)
    _raises("n_points: expected a whole number, got a bool", pair_indices, True)
    _raises("n_points: expected a whole number >= 0, got -1", pair_indices, -1)
    _raises(
        "min_cycles: expected a whole number, got the string '2'", check_cycles, None, CYCLES, "2"
    )
    _raises("attained: expected an array of shape", pose_repeatability, 3.0)
    _raises(
        "registered: expected True or False, got str",
        predicted_rms_error,
        np.zeros((3, 3, 2)),
        np.eye(2),
        P,
        registered="yes",
    )
    _raises(
        "robot: expected a RobotModel, got the string 'se4300'",
        register_by_axes,
        "se4300",
        Q,
        P,
        Q,
        P,
    )
    _raises("axes: expected two axis indices, got 0", register_by_axes, SE, Q, P, Q, P, axes=0)
    _raises(
        r"axes\[1\]: expected a whole number, got 1.5",
        register_by_axes,
        SE,
        Q,
        P,
        Q,
        P,
        axes=(0, 1.5),
    )
    _raises(
        "still_tol: expected a finite number >= 0, got nan",
        register_by_axes,
        SE,
        Q,
        P,
        Q,
        P,
        still_tol=np.nan,
    )
    _raises(
        "still_tol: expected a number, got NoneType",
        register_by_axes,
        SE,
        Q,
        P,
        Q,
        P,
        still_tol=None,
    )
    _raises("s: axis: expected a whole number, got None", check_single_axis_sweep, SE, Q, None, "s")
    _raises("s: axis 7 is not an axis index", check_single_axis_sweep, SE, Q, 7, "s")
    _raises("robot: expected a RobotModel, got the string 'se4300'", iso_cube, "se4300")
    _raises("n_samples: expected a whole number, got 1000.5", iso_cube, SE, n_samples=1000.5)
    _raises(r"tol: expected a number > 0, got -1", iso_cube, SE, tol=-1.0)
    _raises("rng: expected a numpy.random.Generator, got int", iso_cube, SE, rng=0)
    _raises("cube: expected an IsoCube", cycle_program, P)
    _raises("n_cycles: expected a whole number >= 1, got 0", _cycles_of_a_cube, 0)


def _cycles_of_a_cube(n_cycles):
    from wirecal.evaluation import IsoCube

    cube = IsoCube(
        np.zeros(3), 1.0, np.zeros((8, 3)), np.zeros((4, 3)), np.zeros((5, 3)), np.zeros((5, 4))
    )
    return cycle_program(cube, n_cycles)


def test_validate_registers_before_and_after_the_same_way_and_says_how():
    _raises(
        "measured2base_before needs measured2base",
        validate,
        SE,
        SE,
        Q,
        P,
        measured2base_before=np.eye(4),
    )
    v = validate(SE, SE, Q, P, measured2base=np.eye(4), registration="frame fitted with each robot")
    block = v.as_block()
    assert block["registration"] == "frame fitted with each robot"
    assert block["registration_method"] == "given" and block["quantity"] == "position error"
    block = validate(SE, SE, Q, P).as_block()
    assert (
        block["registration"]
        == "best-fit rigid frame fitted with each robot on the validation points"
    )
    assert block["registration_method"] == "best-fit"
