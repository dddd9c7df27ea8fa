"""The shared argument checks (geometry/_checks.py) on hand-built values."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.geometry import (
    check_instance,
    check_int,
    check_points,
    check_rotation,
    check_scalar,
    check_transform,
    pose_from_transform,
)

# Rz(90°) then a translation (1, 2, 3) m, written out by hand
RZ90 = np.array(
    [[0.0, -1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]]
)


def test_a_rigid_transform_passes_unchanged():
    np.testing.assert_array_equal(check_transform(RZ90, "measured2base"), RZ90)
    stack = np.stack([RZ90, np.eye(4)])
    assert check_transform(stack, "poses", batch=True).shape == (2, 4, 4)


@pytest.mark.parametrize(
    ("bad", "why"),
    [
        (np.ones((3, 4)), r"expected a 4x4 transform, got shape \(3, 4\)"),
        (np.ones((4, 4)), "expected a rigid 4x4 transform"),
        (np.diag([1.001, 1.0, 1.0, 1.0]), "expected a rigid"),  # a scale 1e-3 off
        (np.diag([1.0, 1.0, -1.0, 1.0]), "expected a rigid"),  # a reflection, det = -1
        (np.vstack([RZ90[:3], [0.0, 0.0, 0.1, 1.0]]), "last row 0 0 0 1"),  # projective
        (np.where(np.eye(4) > 0, np.nan, 0.0), "row 0 is not finite"),
        ("eye", "got the string 'eye'"),
        (None, "got None"),
    ],
)
def test_a_matrix_that_is_not_a_rigid_transform_is_refused_by_name(bad, why):
    with pytest.raises(DataError, match=rf"^measured2base.*{why}"):
        check_transform(bad, "measured2base")


def test_the_item_of_a_stack_is_named():
    sheared = RZ90.copy()
    sheared[0, 1] += 0.5
    with pytest.raises(DataError, match=r"transform \(item 1\): expected a rigid"):
        pose_from_transform(np.stack([RZ90, sheared]))  # a pose of it would be meaningless


def test_one_rotation_is_repeated_for_every_target():
    r = RZ90[:3, :3]
    out = check_rotation(r, "rotations", n=3)
    assert out.shape == (3, 3, 3) and np.all(out == r)
    with pytest.raises(DataError, match=r"rotations: expected shape \(3, 3\) or \(3, 3, 3\)"):
        check_rotation(np.stack([r, r]), "rotations", n=3)


def test_points_come_back_as_floats_and_non_numbers_are_refused():
    p = check_points([[1, 2, 3]])
    assert p.dtype == np.float64 and p.tolist() == [[1.0, 2.0, 3.0]]
    for bad, why in (
        ("1,2,3", "got the string"),
        ([[True, False, True]], "got booleans"),
        ([[1.0, None, 3.0]], r"got values of type NoneType, float"),
        ([[1.0, "2", 3.0]], r"got text"),
        ([["a", "b", "c"]], r"got text"),
        ([[1.0, 2.0], [1.0, 2.0, 3.0]], "unequal rows"),
    ):
        with pytest.raises(DataError, match=rf"^points: .*{why}"):
            check_points(bad)


def test_numbers_and_counts():
    assert check_scalar(np.float32(0.5), "tol", lo=0.0) == 0.5
    assert check_int(5.0, "n") == 5
    with pytest.raises(DataError, match=r"^radius: expected a number > 0 \[m\], got 0$"):
        check_scalar(0.0, "radius", unit="m", lo=0.0, lo_open=True)
    with pytest.raises(ModelError, match=r"^a: expected a finite number \[m\], got inf$"):
        check_scalar(float("inf"), "a", unit="m", error=ModelError)
    for bad in (2.5, True, "3", None, [1, 2]):
        with pytest.raises(DataError, match=r"^n: expected"):
            check_int(bad, "n")


def test_a_wrong_object_is_named_with_the_expected_type():
    with pytest.raises(DataError, match=r"^robot: expected a dict, got the string 'ur5'$"):
        check_instance("ur5", dict, "robot")
