"""Hayati β keeps the model continuous where two consecutive axes are parallel, while the
equivalent standard-DH description jumps (d ∝ 1/ε for a tilt ε).

Planar 3R arm, standard DH (α = 0 everywhere, links L1, L2, L3): the axes of joints 1 and 2
are parallel. Tilting the axis of joint 2 by ε about y1 is ``j1.beta = ε`` in the Hayati
model. In plain DH the tilted axis meets the axis of joint 1 at a distance ≈ L1/ε, where
the DH frame 1 must then sit.
"""

from __future__ import annotations

import numpy as np
import pytest

from wirecal.kinematics import Joint, RobotModel, tcp_positions

L1, L2, L3 = 0.5, 0.4, 0.3  # m
EPSILONS = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6]  # rad


def _hayati_arm(beta: float) -> RobotModel:
    return RobotModel(
        "planar-3r",
        "dh",
        (
            Joint("j1", a=L1, d=0.0, alpha=0.0, theta=0.0, beta=beta),
            Joint("j2", a=L2, d=0.0, alpha=0.0, theta=0.0),
            Joint("j3", a=L3, d=0.0, alpha=0.0, theta=0.0),
        ),
    )


def _common_normal(p0, u0, p1, u1) -> tuple[float, float]:
    """Parameters (s, t) of the closest points p0 + s u0 and p1 + t u1 of two lines."""
    w = np.subtract(p0, p1)
    a, b, c = np.dot(u0, u0), np.dot(u0, u1), np.dot(u1, u1)
    d, e = np.dot(u0, w), np.dot(u1, w)
    n = np.cross(u0, u1)
    den = np.dot(n, n)  # = a c − b², without the cancellation for nearly parallel lines
    return (b * e - c * d) / den, (a * e - b * d) / den


def _equivalent_dh(eps: float) -> tuple[RobotModel, float, float]:
    """Plain DH (β = 0) of the tilted arm, from the common normal of axis 1 (the z axis)
    and the tilted axis 2 (through (L1, 0, 0), direction (sin ε, 0, cos ε)) at q = 0."""
    u = np.array([np.sin(eps), 0.0, np.cos(eps)])
    s, t = _common_normal([0, 0, 0], [0, 0, 1], [L1, 0, 0], u)
    d1 = s  # axis 1 to the common normal (the axes intersect: a1 = 0)
    d2 = -t  # along the tilted axis, from the intersection back to link 2's normal
    # x1 = z0 × u points along +y: θ1 offset 90°; Rx(ε) about it turns z0 into u; the
    # Hayati x axis of link 1 is −y1 of the DH frame: θ2 offset −90°.
    dh = RobotModel(
        "planar-3r-dh",
        "dh",
        (
            Joint("j1", a=0.0, d=d1, alpha=eps, theta=np.pi / 2),
            Joint("j2", a=L2, d=d2, alpha=0.0, theta=-np.pi / 2),
            Joint("j3", a=L3, d=0.0, alpha=0.0, theta=0.0),
        ),
    )
    return dh, d1, d2


def _planar_tcp(q: np.ndarray) -> np.ndarray:
    """Untilted arm by hand, shape (n, 3) [m]."""
    c1 = np.cumsum(q, axis=1)
    x = L1 * np.cos(c1[:, 0]) + L2 * np.cos(c1[:, 1]) + L3 * np.cos(c1[:, 2])
    y = L1 * np.sin(c1[:, 0]) + L2 * np.sin(c1[:, 1]) + L3 * np.sin(c1[:, 2])
    return np.stack([x, y, np.zeros_like(x)], axis=1)


def test_tcp_changes_by_order_epsilon_with_hayati_beta() -> None:
    """A tilt ε of axis 2 about y1 moves the TCP by ε·(y1 × (p − o1)) + O(ε²) — continuous,
    with the first-order term derived by hand from the planar geometry."""
    q = np.random.default_rng(8).uniform(-np.pi, np.pi, size=(20, 3))
    p0 = _planar_tcp(q)
    np.testing.assert_allclose(tcp_positions(_hayati_arm(0.0), q), p0, atol=1e-15)  # m
    o1 = np.stack([L1 * np.cos(q[:, 0]), L1 * np.sin(q[:, 0]), np.zeros(20)], axis=1)
    y1 = np.stack([-np.sin(q[:, 0]), np.cos(q[:, 0]), np.zeros(20)], axis=1)
    slope = np.cross(y1, p0 - o1)  # m/rad
    for eps in EPSILONS:
        moved = tcp_positions(_hayati_arm(eps), q) - p0
        assert np.max(np.linalg.norm(moved, axis=1)) <= (L2 + L3) * eps  # m
        np.testing.assert_allclose(moved / eps, slope, atol=(L2 + L3) * eps)  # m/rad


def test_the_equivalent_dh_offset_jumps_like_one_over_epsilon() -> None:
    """Same tilts: the DH d of joints 1 and 2 is ≈ ∓L1/ε (0 at ε = 0), yet the two
    descriptions give the same TCP."""
    q = np.random.default_rng(9).uniform(-np.pi, np.pi, size=(20, 3))
    for eps in EPSILONS:
        dh, d1, d2 = _equivalent_dh(eps)
        np.testing.assert_allclose(d1 * np.tan(eps), -L1, rtol=1e-9)  # unitless
        np.testing.assert_allclose(d2 * np.sin(eps), L1, rtol=1e-9)  # unitless
        assert abs(d1) > 0.5 * L1 / eps and abs(d2) > 0.5 * L1 / eps
        # DH with |d| up to 5e5 m loses about |d|·1e-16 to round-off
        np.testing.assert_allclose(
            tcp_positions(dh, q), tcp_positions(_hayati_arm(eps), q), atol=1e-9
        )  # m


@pytest.mark.parametrize("eps", [1e-4, 1e-6])
def test_tilt_of_plus_and_minus_epsilon_is_continuous_in_beta_but_not_in_dh_d(
    eps: float,
) -> None:
    """±ε are a TCP distance O(ε) apart with β = ±ε, while DH d flips from −L1/ε to +L1/ε."""
    q = np.zeros((1, 3))
    gap = tcp_positions(_hayati_arm(eps), q) - tcp_positions(_hayati_arm(-eps), q)
    assert np.linalg.norm(gap) <= 2 * (L2 + L3) * eps  # m
    _, d_plus, _ = _equivalent_dh(eps)
    _, d_minus, _ = _equivalent_dh(-eps)
    assert abs(d_plus - d_minus) > L1 / eps  # m
