"""Line, plane and circle fits against hand-worked and known-truth cases."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.geometry import fit_circle, fit_line, fit_plane, rot_x, rot_z


def _circle_points(centre, normal_rot, radius, angles):
    """Points of a circle: in-plane (cos φ, sin φ, 0) R, rotated by normal_rot."""
    local = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1) * radius
    return centre + local @ normal_rot.T


def test_line_fit_of_four_points_matches_hand_result():
    # Points (±1, ±0.1, 0): centroid 0; the TLS direction is x (spread 1 along x against 0.1
    # along y); every point is 0.1 from the x axis, so the residuals are 0.1 and the RMS 0.1.
    pts = np.array([[-1.0, 0.1, 0.0], [-1.0, -0.1, 0.0], [1.0, 0.1, 0.0], [1.0, -0.1, 0.0]])
    fit = fit_line(pts)
    np.testing.assert_allclose(fit.point, [0.0, 0.0, 0.0], atol=1e-15)  # m
    np.testing.assert_allclose(fit.direction, [1.0, 0.0, 0.0], atol=1e-12)  # unit
    np.testing.assert_allclose(fit.residuals, 0.1, atol=1e-12)  # m
    np.testing.assert_allclose(fit.rms, 0.1, atol=1e-12)  # m


def test_line_fit_recovers_a_known_line_through_exact_points():
    rng = np.random.default_rng(3)
    point, direction = rng.normal(size=3), rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    s = np.sort(rng.uniform(-2.0, 2.0, 12))
    fit = fit_line(point + s[:, None] * direction)
    np.testing.assert_allclose(fit.direction, direction, atol=1e-12)  # unit, oriented first→last
    # The fitted point is on the true line: its offset from `point` is parallel to direction.
    off = fit.point - point
    np.testing.assert_allclose(off - (off @ direction) * direction, 0.0, atol=1e-12)  # m
    np.testing.assert_allclose(fit.residuals, 0.0, atol=1e-12)  # m


def test_plane_fit_of_a_saddle_matches_hand_result():
    # Corners (±1, ±1) with z = +0.1 where x·y > 0 and −0.1 otherwise: centroid 0, the best
    # plane is z = 0 by symmetry, and each point is 0.1 from it.
    pts = np.array([[1, 1, 0.1], [-1, -1, 0.1], [1, -1, -0.1], [-1, 1, -0.1]], dtype=float)
    fit = fit_plane(pts)
    np.testing.assert_allclose(fit.point, 0.0, atol=1e-15)  # m
    np.testing.assert_allclose(abs(fit.normal[2]), 1.0, atol=1e-12)  # unit
    np.testing.assert_allclose(np.abs(fit.residuals), 0.1, atol=1e-12)  # m
    np.testing.assert_allclose(fit.residuals * np.sign(fit.normal[2]), pts[:, 2], atol=1e-12)
    np.testing.assert_allclose(fit.rms, 0.1, atol=1e-12)  # m


def test_circle_fit_recovers_a_known_arc_exactly():
    rng = np.random.default_rng(7)
    centre = rng.normal(size=3)
    rot = rot_z(0.7) @ rot_x(1.1)
    pts = _circle_points(centre, rot, 0.85, np.linspace(0.2, 1.9, 9))  # a 97° arc
    fit = fit_circle(pts)
    np.testing.assert_allclose(fit.centre, centre, atol=1e-12)  # m
    np.testing.assert_allclose(fit.radius, 0.85, atol=1e-12)  # m
    # Counter-clockwise about rot e_z, so the normal is rot e_z.
    np.testing.assert_allclose(fit.normal, rot[:, 2], atol=1e-12)  # unit
    np.testing.assert_allclose(fit.residuals, 0.0, atol=1e-12)  # m


def test_circle_normal_follows_the_order_of_the_points():
    rot = rot_x(0.3)
    pts = _circle_points(np.zeros(3), rot, 1.0, np.linspace(0.0, 2.0, 7))
    np.testing.assert_allclose(fit_circle(pts[::-1]).normal, -rot[:, 2], atol=1e-12)  # unit


def test_circle_residuals_split_into_radial_and_out_of_plane_parts():
    # Points at angles 0, 90, 180, 270 deg in z = 0 with radii 1.1, 0.9, 1.1, 0.9: centre 0
    # by the x → −x, y → −y symmetry, then R = mean radius = 1; radial residuals +0.1, −0.1,
    # +0.1, −0.1; all in z = 0 so the out-of-plane parts are 0.
    pts = np.array([[1.1, 0, 0], [0, 0.9, 0], [-1.1, 0, 0], [0, -0.9, 0]])
    fit = fit_circle(pts)
    np.testing.assert_allclose(fit.centre, 0.0, atol=1e-12)  # m
    np.testing.assert_allclose(fit.radius, 1.0, atol=1e-12)  # m
    np.testing.assert_allclose(fit.radial_residuals, [0.1, -0.1, 0.1, -0.1], atol=1e-12)  # m
    np.testing.assert_allclose(fit.plane_residuals, 0.0, atol=1e-12)  # m
    np.testing.assert_allclose(fit.rms, 0.1, atol=1e-12)  # m


def test_circle_fit_noise_matches_the_linearised_prediction_on_a_full_circle():
    # For n equally spaced points with in-plane noise σ the geometric fit is linear least
    # squares to first order with Jacobian rows (−cos φ, −sin φ, −1); JᵀJ = diag(n/2, n/2, n)
    # (Σcos² = Σsin² = n/2, cross sums 0), so std(centre x, y) = σ·sqrt(2/n), std(R) = σ/sqrt(n).
    n, sigma, radius, trials = 20, 1e-4, 0.5, 400
    rng = np.random.default_rng(11)
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    clean = _circle_points(np.zeros(3), np.eye(3), radius, angles)
    est = []
    for _ in range(trials):
        noisy = clean + sigma * np.concatenate([rng.normal(size=(n, 2)), np.zeros((n, 1))], 1)
        fit = fit_circle(noisy)
        est.append([fit.centre[0], fit.centre[1], fit.radius])
    est = np.array(est)
    predicted = sigma * np.array([np.sqrt(2 / n), np.sqrt(2 / n), np.sqrt(1 / n)])
    # 400 samples: the sample std is within ±15 % of the true one with > 99.9 % probability.
    np.testing.assert_allclose(est.std(axis=0, ddof=1), predicted, rtol=0.15)
    np.testing.assert_allclose(est.mean(axis=0), [0, 0, radius], atol=4 * predicted.max() / 20)


@pytest.mark.parametrize("fit", [fit_line, fit_plane, fit_circle])
def test_fits_reject_points_of_wrong_shape(fit):
    with pytest.raises(DataError, match=r"expected shape \(n_points, 3\), got shape \(4, 2\)"):
        fit(np.zeros((4, 2)))


@pytest.mark.parametrize(("fit", "need"), [(fit_line, 2), (fit_plane, 3), (fit_circle, 3)])
def test_fits_reject_too_few_points(fit, need):
    with pytest.raises(DataError, match=f"need at least {need} points, got 1"):
        fit(np.zeros((1, 3)))


def test_fits_name_the_first_non_finite_row():
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [0, np.nan, 0], [1, 1, 0]])
    with pytest.raises(DataError, match="row 2 is not finite"):
        fit_plane(pts)


def test_line_fit_rejects_coincident_points():
    with pytest.raises(DataError, match="all 3 points coincide"):
        fit_line(np.ones((3, 3)))


@pytest.mark.parametrize("fit", [fit_plane, fit_circle])
def test_plane_and_circle_fits_reject_collinear_points(fit):
    pts = np.outer(np.linspace(0, 1, 5), [1.0, 2.0, 3.0])
    with pytest.raises(DataError, match="collinear"):
        fit(pts)


def test_circle_fit_rejects_points_on_a_line_within_noise():
    rng = np.random.default_rng(5)
    pts = np.outer(np.linspace(0, 1, 6), [1.0, 0.0, 0.0]) + 1e-8 * rng.normal(size=(6, 3))
    with pytest.raises(DataError, match="lie on a line within noise"):
        fit_circle(pts)
