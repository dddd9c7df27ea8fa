"""Best-fit rigid transform (Kabsch / Umeyama) against hand-worked and known-truth cases."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.geometry import fit_rigid_transform, transform_from_pose


def _apply(a2b, pts):
    return pts @ a2b[:3, :3].T + a2b[:3, 3]


def test_rigid_fit_matches_a_hand_worked_quarter_turn():
    # R = Rz(90°) maps (1,0,0) → (0,1,0), (0,1,0) → (−1,0,0), z unchanged; t = (1, 2, 3).
    # So A = e_x, e_y, e_z, 0 map to B = (1,3,3), (0,2,3), (1,2,4), (1,2,3).
    a = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]])
    b = np.array([[1.0, 3, 3], [0, 2, 3], [1, 2, 4], [1, 2, 3]])
    fit = fit_rigid_transform(a, b)
    expected = np.array([[0.0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    np.testing.assert_allclose(fit.A2B, expected, atol=1e-12)  # m and unitless rotation
    np.testing.assert_allclose(fit.residuals, 0.0, atol=1e-12)  # m
    assert fit.scale == 1.0


def test_rigid_fit_recovers_a_random_transform_from_exact_points():
    rng = np.random.default_rng(0)
    a2b = transform_from_pose(np.r_[rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3)])
    a = rng.uniform(-1, 1, (10, 3))
    fit = fit_rigid_transform(a, _apply(a2b, a))
    np.testing.assert_allclose(fit.A2B, a2b, atol=1e-12)  # m
    np.testing.assert_allclose(fit.rms, 0.0, atol=1e-12)  # m


def test_rigid_fit_returns_a_proper_rotation_for_mirrored_points():
    # B is A mirrored in z = 0: the unconstrained orthogonal fit would be the reflection
    # diag(1, 1, −1); the proper-rotation fit must keep det R = +1 and so leave residuals.
    rng = np.random.default_rng(1)
    a = rng.uniform(-1, 1, (8, 3))
    b = a * [1.0, 1.0, -1.0]
    fit = fit_rigid_transform(a, b)
    np.testing.assert_allclose(np.linalg.det(fit.rotation), 1.0, atol=1e-12)
    np.testing.assert_allclose(fit.rotation.T @ fit.rotation, np.eye(3), atol=1e-12)
    assert fit.rms > 0.1


def test_similarity_fit_recovers_the_scale_only_when_asked():
    rng = np.random.default_rng(2)
    a2b = transform_from_pose([0.3, -0.2, 0.5, 0.1, 0.4, -0.7])
    a = rng.uniform(-1, 1, (6, 3))
    b = 2.0 * (a @ a2b[:3, :3].T) + a2b[:3, 3]
    scaled = fit_rigid_transform(a, b, with_scale=True)
    np.testing.assert_allclose(scaled.scale, 2.0, atol=1e-12)
    np.testing.assert_allclose(scaled.rotation, a2b[:3, :3], atol=1e-12)
    np.testing.assert_allclose(scaled.A2B[:3, :3], 2.0 * a2b[:3, :3], atol=1e-12)
    np.testing.assert_allclose(scaled.residuals, 0.0, atol=1e-12)  # m
    rigid = fit_rigid_transform(a, b)
    assert rigid.scale == 1.0
    assert rigid.rms > 0.1


def test_zero_weight_removes_an_outlier_from_the_fit():
    rng = np.random.default_rng(4)
    a2b = transform_from_pose([1.0, 0.0, -1.0, 0.2, -0.3, 0.4])
    a = rng.uniform(-1, 1, (7, 3))
    b = _apply(a2b, a)
    b[3] += [0.5, 0.0, 0.0]
    w = np.ones(7)
    w[3] = 0.0
    fit = fit_rigid_transform(a, b, weights=w)
    np.testing.assert_allclose(fit.A2B, a2b, atol=1e-12)  # m
    np.testing.assert_allclose(fit.residuals[3], 0.5, atol=1e-12)  # m: the outlier's offset


def test_weighted_translation_of_two_point_sets_is_the_weighted_mean_shift():
    # A: a square in z = 0; B: A with opposite corners 0 and 2 lifted by 0.4 in z, weights
    # 3, 1, 3, 1. Weighted centroids: A at 0, B at z = (3·0.4 + 3·0.4) / 8 = 0.3. Centred B
    # has z = 0.1, −0.3, 0.1, −0.3, and Σ w_i z_i (x_i, y_i) = 0.3(1,1) − 0.3(−1,1)
    # + 0.3(−1,−1) − 0.3(1,−1) = 0, so the cross-covariance is A's own (diagonal): R = I.
    a = np.array([[1.0, 1, 0], [-1, 1, 0], [-1, -1, 0], [1, -1, 0]])
    b = a.copy()
    b[[0, 2], 2] += 0.4
    w = np.array([3.0, 1.0, 3.0, 1.0])
    fit = fit_rigid_transform(a, b, weights=w)
    np.testing.assert_allclose(fit.translation, [0.0, 0.0, 0.3], atol=1e-12)  # m
    np.testing.assert_allclose(fit.rotation, np.eye(3), atol=1e-12)


def test_rigid_fit_rejects_point_sets_of_different_shapes():
    with pytest.raises(DataError, match=r"same shape, got \(4, 3\) and \(5, 3\)"):
        fit_rigid_transform(np.zeros((4, 3)), np.zeros((5, 3)))


def test_rigid_fit_rejects_points_that_are_not_three_dimensional():
    with pytest.raises(DataError, match=r"points_in_b: expected shape \(n_points, 3\)"):
        fit_rigid_transform(np.zeros((4, 3)), np.zeros((4, 2)))


def test_rigid_fit_rejects_fewer_than_three_points():
    with pytest.raises(DataError, match="points_in_a: need at least 3 points, got 2"):
        fit_rigid_transform(np.zeros((2, 3)), np.zeros((2, 3)))


def test_rigid_fit_rejects_collinear_points():
    a = np.outer(np.arange(5.0), [1.0, 1.0, 0.0])
    with pytest.raises(DataError, match="coincident or collinear"):
        fit_rigid_transform(a, a + 1.0)


def test_rigid_fit_names_a_negative_weight():
    a = np.eye(3)
    with pytest.raises(DataError, match=r"weights: entry 1 must be >= 0, got -1"):
        fit_rigid_transform(a, a, weights=[1.0, -1.0, 1.0])


def test_rigid_fit_rejects_weights_of_the_wrong_length():
    with pytest.raises(DataError, match=r"weights: expected shape \(3,\), got shape \(2,\)"):
        fit_rigid_transform(np.eye(3), np.eye(3), weights=[1.0, 1.0])


def test_rigid_fit_rejects_all_zero_weights():
    with pytest.raises(DataError, match="at least one weight must be positive"):
        fit_rigid_transform(np.eye(3), np.eye(3), weights=[0.0, 0.0, 0.0])
