"""SE(3) helpers: elementary rotations, the Trans·Rz·Ry·Rx pose convention of every file,
and its inverse (with the gimbal lock)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wirecal._errors import DataError
from wirecal.geometry import (
    matrix_from_euler_zyx,
    pose_from_transform,
    rot_x,
    rot_y,
    rot_z,
    transform_from_pose,
)


def test_quarter_turns_map_the_unit_axes_as_the_right_hand_rule_says() -> None:
    e_x, e_y, e_z = np.eye(3)
    np.testing.assert_allclose(rot_x(np.pi / 2) @ e_y, e_z, atol=1e-15)
    np.testing.assert_allclose(rot_y(np.pi / 2) @ e_z, e_x, atol=1e-15)
    np.testing.assert_allclose(rot_z(np.pi / 2) @ e_x, e_y, atol=1e-15)


def test_rotations_of_an_angle_array_have_the_batch_shape_first() -> None:
    angles = np.linspace(-1.0, 1.0, 6).reshape(2, 3)
    r = rot_z(angles)
    assert r.shape == (2, 3, 3, 3)
    np.testing.assert_allclose(r[1, 2], rot_z(angles[1, 2]), atol=0)


def test_pose_vector_means_translation_then_rz_ry_rx() -> None:
    """[x, y, z, rx, ry, rz] = (0.1, 0.2, 0.3, 90°, 0, 90°): Rz(90°) Rx(90°) takes
    e_y -> e_z (Rx) -> e_z (Rz), e_z -> −e_y -> e_x, e_x -> e_x -> e_y."""
    t = transform_from_pose([0.1, 0.2, 0.3, np.pi / 2, 0.0, np.pi / 2])
    np.testing.assert_allclose(t[:3, :3], [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(t[:3, 3], [0.1, 0.2, 0.3], atol=0)  # m
    np.testing.assert_allclose(t[3], [0, 0, 0, 1], atol=0)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.floats(-np.pi + 1e-9, np.pi - 1e-9),
    st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3),
    st.floats(-np.pi + 1e-9, np.pi - 1e-9),
)
def test_pose_from_transform_inverts_transform_from_pose(xyz, rx, ry, rz) -> None:
    pose = np.array([*xyz, rx, ry, rz])
    np.testing.assert_allclose(pose_from_transform(transform_from_pose(pose)), pose, atol=1e-9)


def test_pose_from_transform_at_the_gimbal_lock_gives_the_same_rotation() -> None:
    for ry in (np.pi / 2, -np.pi / 2):
        t = transform_from_pose([0.0, 0.0, 0.0, 0.4, ry, -0.7])
        pose = pose_from_transform(t)
        assert pose[3] == 0.0  # rx set to 0, rz absorbs the rotation
        np.testing.assert_allclose(transform_from_pose(pose), t, atol=1e-12)


def test_euler_matrix_is_the_product_of_the_elementary_rotations() -> None:
    rx, ry, rz = 0.3, -0.5, 1.9
    np.testing.assert_allclose(
        matrix_from_euler_zyx(rx, ry, rz), rot_z(rz) @ rot_y(ry) @ rot_x(rx), atol=1e-15
    )


def test_batched_poses_round_trip() -> None:
    rng = np.random.default_rng(1)
    poses = np.column_stack(
        [
            rng.uniform(-1, 1, (50, 3)),
            rng.uniform(-3, 3, (50, 1)),
            rng.uniform(-1.5, 1.5, (50, 1)),
            rng.uniform(-3, 3, (50, 1)),
        ]
    )
    t = transform_from_pose(poses)
    assert t.shape == (50, 4, 4)
    np.testing.assert_allclose(pose_from_transform(t), poses, atol=1e-12)


def test_wrong_shapes_are_rejected_with_what_was_expected() -> None:
    with pytest.raises(DataError, match=r"pose: expected 6 values .*got shape \(5,\)"):
        transform_from_pose(np.zeros(5))
    with pytest.raises(DataError, match=r"transform: expected 4x4 .*got shape \(3, 4\)"):
        pose_from_transform(np.zeros((3, 4)))
