"""The sensitivity coefficient S(P) (planning/_sensitivity.py, docs/sensitivity.md)."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal import DataError
from wirecal.measurement import Wire, rig_1d
from wirecal.planning import rig_sensitivity, sensitivity_coefficient, wrap_error


def _wrap_gradient_fd(wire: Wire, p: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite differences of the wrap error, shape (n, 3) [m/m]."""
    g = np.zeros_like(p)
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        g[:, i] = (wrap_error(wire, p + d) - wrap_error(wire, p - d)) / (2 * h)
    return g


def test_monte_carlo_coefficient_tends_to_the_wrap_error_gradient_over_root_three():
    # isotropic perturbations δ: E[(g·δ)²] = |g|² E|δ|² / 3, so S → |∇e| / √3
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius=0.015)
    p = np.array([[-1.2, 0.4, 0.9], [-0.5, -0.2, 0.3], [0.8, 0.0, 1.5]])
    expected = np.linalg.norm(_wrap_gradient_fd(wire, p), axis=1) / np.sqrt(3.0)
    s = sensitivity_coefficient(wire, p, radius=1e-3, n_samples=20000, rng=np.random.default_rng(3))
    np.testing.assert_allclose(s, expected, rtol=0.03, atol=0)  # dimensionless


def test_an_eyelet_without_pulley_has_no_wrap_error_and_zero_sensitivity():
    wire = Wire("w1", (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), radius=0.0)
    p = np.random.default_rng(0).uniform(-2, 2, size=(20, 3))
    np.testing.assert_allclose(wrap_error(wire, p), 0.0, atol=1e-12)  # [m]
    s = sensitivity_coefficient(wire, p, rng=np.random.default_rng(1))
    np.testing.assert_allclose(s, 0.0, atol=1e-9)


def test_wrap_error_above_the_pulley_equals_arc_plus_tangent_minus_distance():
    # target straight above A (s = 0) at height h: centre C = (0, 0, r), |PC| = h − r,
    # tangent √((h−r)² − r²), wrap π/2 + asin(r/(h−r)) (a quarter turn to the top and on)
    r, h = 0.015, 0.5
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius=r)
    arc = r * (np.pi / 2 + np.arcsin(r / (h - r)))
    expected = arc + np.sqrt((h - r) ** 2 - r**2) - h
    np.testing.assert_allclose(wrap_error(wire, [[0.0, 0.0, h]]), [expected], atol=1e-12)


def test_rig_sensitivity_marks_targets_inside_a_pulley_and_the_wire_function_refuses_them():
    rig = rig_1d((2.0, 0.0, 0.0), radius=0.015)
    tcp = np.array([[2.0, 0.0, 0.015], [1.0, 0.0, 0.5]])  # the first at the pulley centre
    s = rig_sensitivity(rig, tcp, rng=np.random.default_rng(0))
    assert s.shape == (2, 1) and np.isnan(s[0, 0]) and np.isfinite(s[1, 0])
    with pytest.raises(DataError, match="inside the pulley"):
        sensitivity_coefficient(rig.wires[0], rig.to_rig(tcp), rng=np.random.default_rng(0))


def test_sensitivity_arguments_are_checked():
    wire = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius=0.015)
    with pytest.raises(DataError, match=r"expected shape \(n_points, 3\)"):
        sensitivity_coefficient(wire, np.ones(3))
    with pytest.raises(DataError, match="n_samples: expected a whole number >= 1"):
        rig_sensitivity(rig_1d(), [[1.0, 0.0, 0.5]], n_samples=0)


def test_same_seed_gives_the_same_coefficients():
    rig = rig_1d()
    tcp = np.array([[1.0, 0.3, 0.5], [0.4, -1.0, 1.2]])
    a = rig_sensitivity(rig, tcp, rng=np.random.default_rng(7))
    b = rig_sensitivity(rig, tcp, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
