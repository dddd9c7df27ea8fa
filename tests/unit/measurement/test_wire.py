"""Wire over a swivelling pulley: hand-derived cases, the paper's eq. (1)-(2), gradients."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.measurement import (
    WIRE_FIELDS,
    Wire,
    angles_from_axis,
    axis_from_angles,
    evaluate_wires,
    wire_gradients,
    wire_reading,
)

R = 0.015  # pulley radius of the paper [m]


def _fd_point(wire: Wire, points: np.ndarray, h: float = 1e-6) -> np.ndarray:
    out = np.zeros_like(points)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        out[:, j] = (wire_reading(wire, points + e) - wire_reading(wire, points - e)) / (2 * h)
    return out


def test_on_axis_target_in_front_reads_the_distance_without_wrap():
    wire = Wire("w1", (0.1, 0.2, 0.3), (0.0, 1.0, 0.0), radius=R)
    dist = np.array([0.05, 0.5, 1.0, 3.0])
    points = np.array(wire.anchor) + dist[:, None] * np.array([0.0, 1.0, 0.0])
    ev = evaluate_wires(points, [wire.anchor], [wire.axis], [R], [0.0], [1.0])
    np.testing.assert_allclose(wire_reading(wire, points), dist, atol=1e-12)  # m
    np.testing.assert_allclose(ev.wrap[:, 0], 0.0, atol=1e-12)  # rad


def test_target_above_pulley_centre_wraps_quarter_turn_plus_tangent_angle():
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius=R)
    height = np.array([0.1, 0.7, 2.0])
    points = np.stack([np.zeros(3), np.zeros(3), height], axis=1)
    d = height - R  # distance from the pulley centre (0, 0, r)
    wrap = np.pi / 2 + np.arcsin(R / d)
    ev = evaluate_wires(points, [wire.anchor], [wire.axis], [R], [0.0], [1.0])
    np.testing.assert_allclose(ev.wrap[:, 0], wrap, atol=1e-12)  # rad
    np.testing.assert_allclose(
        wire_reading(wire, points), R * wrap + np.sqrt(d**2 - R**2), atol=1e-12
    )  # m


def test_zero_radius_reading_is_the_distance_plus_offset_times_scale():
    rng = np.random.default_rng(3)
    points = rng.uniform(-2, 2, (200, 3))
    wire = Wire("w1", (0.3, -0.1, 0.2), (0.2, 0.5, -0.8), radius=0.0, offset=0.25, scale=1.002)
    dist = np.linalg.norm(points - np.array(wire.anchor), axis=1)
    np.testing.assert_allclose(wire_reading(wire, points), 0.25 + 1.002 * dist, atol=1e-12)  # m


def _paper_reading(points: np.ndarray, a: float, r: float) -> np.ndarray:
    """Luo et al. 2017 eq. (1)-(2) for wire 1 at (−a, 0, 0), with the typo in β corrected."""
    x = points[:, 0]
    l_op = np.linalg.norm(points, axis=1)
    theta = np.arccos(-x / l_op) - np.arctan(r / a)
    l_or = np.sqrt(a**2 + r**2)
    l_pr = np.sqrt(l_op**2 + l_or**2 - 2 * l_op * l_or * np.cos(theta))
    alpha = np.arctan(a / r)
    delta = np.arccos(r / l_pr)
    beta = np.arccos((l_pr**2 + a**2 + r**2 - l_op**2) / (2 * l_pr * l_or))
    return np.sqrt(l_pr**2 - r**2) + r * (2 * np.pi - alpha - beta - delta)


def test_paper_formula_agrees_with_the_wire_model_over_a_grid():
    a = 1.0
    wire = Wire("w1", (-a, 0.0, 0.0), (-1.0, 0.0, 0.0), radius=R)
    g = np.meshgrid(
        np.linspace(-2.5, 2.5, 21), np.linspace(-2.5, 2.5, 21), np.linspace(0.05, 2.5, 11)
    )
    points = np.stack([c.ravel() for c in g], axis=1)
    np.testing.assert_allclose(
        wire_reading(wire, points), _paper_reading(points, a, R), rtol=0, atol=1e-9
    )  # m


def test_gradient_wrt_point_matches_central_differences_and_is_a_scaled_unit_vector():
    rng = np.random.default_rng(7)
    wire = Wire("w1", (0.1, -0.2, 0.05), (0.3, -0.8, 0.2), radius=R, offset=0.1, scale=1.01)
    points = rng.uniform(-2.0, 2.0, (100, 3))
    _, d_point, _ = wire_gradients(wire, points)
    np.testing.assert_allclose(d_point, _fd_point(wire, points), atol=1e-7)  # m/m
    np.testing.assert_allclose(np.linalg.norm(d_point, axis=1), 1.01, atol=1e-12)


def test_gradient_wrt_wire_parameters_matches_central_differences():
    rng = np.random.default_rng(8)
    wire = Wire("w1", (0.1, -0.2, 0.05), (0.3, -0.8, 0.2), radius=R, offset=0.1, scale=1.01)
    points = rng.uniform(-2.0, 2.0, (100, 3))
    _, _, d_wire = wire_gradients(wire, points)
    v = wire.parameter_values()
    h = 1e-6
    for j, name in enumerate(WIRE_FIELDS):
        e = np.zeros(v.size)
        e[j] = h
        fd = (
            wire_reading(wire.with_parameters(v + e), points)
            - wire_reading(wire.with_parameters(v - e), points)
        ) / (2 * h)
        np.testing.assert_allclose(d_wire[:, j], fd, atol=1e-7, err_msg=name)  # m per unit


def test_gradients_stay_finite_on_the_axis_and_equal_the_axis_in_front():
    wire = Wire("w1", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), radius=R)
    points = np.array([[0.0, 0.0, 1.5], [0.0, 0.0, -1.5]])
    _, d_point, d_wire = wire_gradients(wire, points)
    assert np.all(np.isfinite(d_point)) and np.all(np.isfinite(d_wire))
    np.testing.assert_allclose(d_point[0], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(d_wire[0, 5:], [0.0, 0.0, 0.0], atol=1e-12)  # axis, radius
    np.testing.assert_allclose(np.linalg.norm(d_point[1]), 1.0, atol=1e-12)


def test_reading_near_the_axis_in_front_is_continuous():
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius=R)
    on = wire_reading(wire, np.array([[1.2, 0.0, 0.0]]))
    off = wire_reading(wire, np.array([[1.2, 1e-7, 0.0], [1.2, 0.0, -1e-7]]))
    np.testing.assert_allclose(off, on[0], atol=1e-12)  # m


def test_axis_angles_round_trip():
    rng = np.random.default_rng(1)
    u = rng.normal(size=(50, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    np.testing.assert_allclose(axis_from_angles(*angles_from_axis(u)), u, atol=1e-12)


def test_wire_with_zero_length_axis_is_rejected():
    with pytest.raises(ModelError, match=r"wire 'w2': axis has zero length"):
        Wire("w2", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), radius=R)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"radius": -0.01}, r"radius must be >= 0"),
        ({"scale": 0.0}, r"scale must be > 0"),
        ({"offset": float("nan")}, r"offset: expected a finite number"),
        ({"anchor": (0.0, float("inf"), 0.0)}, r"anchor: entry 1 is not finite"),
    ],
)
def test_wire_rejects_bad_values(kwargs, message):
    base = {"name": "w1", "anchor": (0.0, 0.0, 0.0), "axis": (1.0, 0.0, 0.0)}
    with pytest.raises(ModelError, match=message):
        Wire(**{**base, **kwargs})


def test_target_inside_the_pulley_is_an_error_naming_point_and_wire():
    wire = Wire("w3", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius=R)
    points = np.array([[1.0, 0.0, 1.0], [0.0, 0.0, R]])
    with pytest.raises(DataError, match=r"point 1: inside the pulley of wire 'w3'"):
        wire_reading(wire, points)


def test_points_with_wrong_shape_are_rejected():
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(DataError, match=r"expected shape \(n_points, 3\), got shape \(3,\)"):
        wire_reading(wire, np.zeros(3))


def test_with_parameters_rejects_a_wrong_length():
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(DataError, match=r"parameter values: expected shape \(8,\)"):
        wire.with_parameters(np.zeros(5))
