"""``transform_points`` and ``invert_transform`` (issue 11.5): the one place where a rigid
transform moves points, refusing what is not a rigid homogeneous transform."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.geometry import invert_transform, transform_from_pose, transform_points

# Rz(90°) then a shift (1, 2, 3) m: x -> y, y -> -x, by hand
RZ90_SHIFT = np.array(
    [[0.0, -1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]]
)


def test_points_move_by_rotation_then_translation():
    pts = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    expected = np.array([[1.0, 3.0, 3.0], [0.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    np.testing.assert_allclose(transform_points(RZ90_SHIFT, pts), expected, atol=1e-15)  # m
    np.testing.assert_allclose(transform_points(RZ90_SHIFT, pts[0]), expected[0], atol=1e-15)


def test_a_stack_of_transforms_moves_one_point_each():
    a2b = np.stack([RZ90_SHIFT, np.eye(4)])
    out = transform_points(a2b, [[1.0, 0.0, 0.0], [4.0, 5.0, 6.0]])
    np.testing.assert_allclose(out, [[1.0, 3.0, 3.0], [4.0, 5.0, 6.0]], atol=1e-15)
    with pytest.raises(DataError, match="one transform per point"):
        transform_points(a2b, np.zeros((3, 3)))


def test_inverse_undoes_the_transform_and_matches_the_matrix_inverse():
    a2b = transform_from_pose([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    b2a = invert_transform(a2b)
    np.testing.assert_allclose(b2a, np.linalg.inv(a2b), atol=1e-14)
    pts = np.random.default_rng(3).normal(size=(20, 3))
    np.testing.assert_allclose(transform_points(b2a, transform_points(a2b, pts)), pts, atol=1e-14)


@pytest.mark.parametrize(
    ("bad", "why"),
    [
        (np.ones((3, 4)), r"expected 4x4 transforms, .* got shape \(3, 4\)"),
        (np.ones((4, 4)), "expected a rigid 4x4 transform"),
        (2.0 * np.eye(4), "expected a rigid 4x4 transform"),  # scaled
        (np.diag([1.0, 1.0, -1.0, 1.0]), "expected a rigid 4x4 transform"),  # a mirror
        (np.vstack([np.eye(4)[:3], [0.1, 0.0, 0.0, 1.0]]), "last row 0 0 0 1"),  # projective
    ],
)
def test_what_is_not_a_rigid_transform_is_refused(bad, why):
    with pytest.raises(DataError, match=rf"^frame.*{why}"):
        transform_points(bad, [0.0, 0.0, 0.0], name="frame")
    with pytest.raises(DataError, match=why):
        invert_transform(bad)


def test_points_must_be_finite_rows_of_three_unless_nan_is_allowed():
    with pytest.raises(DataError, match=r"points: expected points of shape \(3,\) or \(n, 3\)"):
        transform_points(np.eye(4), np.zeros((2, 2)))
    with pytest.raises(DataError, match="points: row 1 is not finite"):
        transform_points(np.eye(4), [[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])
    out = transform_points(RZ90_SHIFT, [[np.nan] * 3, [1.0, 0.0, 0.0]], allow_nan=True)
    assert np.isnan(out[0]).all() and out[1].tolist() == [1.0, 3.0, 3.0]
    with pytest.raises(DataError, match="not finite"):
        transform_points(np.eye(4), [[np.inf, 0.0, 0.0]], allow_nan=True)
