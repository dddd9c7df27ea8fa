"""Noise and repeatability models: distributions checked against their closed-form moments."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.measurement import (
    WireNoise,
    add_reading_noise,
    draw_rig_errors,
    points_in_sphere,
    quantise,
    rig_1d,
    rig_3wire,
    rig_multiplexed,
    rig_readings,
    rig_with_errors,
    simulate_readings,
)

R = 0.015


def test_points_in_sphere_are_uniform_in_the_ball():
    rng = np.random.default_rng(1)
    p = points_in_sphere(np.array([[1.0, 2.0, 3.0]]), 1e-3, 40000, rng)[0]
    rho = np.linalg.norm(p - [1.0, 2.0, 3.0], axis=1)
    assert rho.max() <= 1e-3
    # uniform ball: P(ρ < R/2) = 1/8, E[ρ] = 3R/4, per-coordinate variance R²/5
    np.testing.assert_allclose(np.mean(rho < 0.5e-3), 1 / 8, atol=0.01)
    np.testing.assert_allclose(rho.mean(), 0.75e-3, rtol=0.01)
    np.testing.assert_allclose(p.var(axis=0), 1e-6 / 5, rtol=0.05)  # m²


def test_gaussian_and_linearity_noise_have_their_standard_deviations():
    rng = np.random.default_rng(2)
    x = np.full((50000, 2), 1.0)
    g = add_reading_noise(x, WireNoise(sigma=(1e-4, 2e-4)), rng) - 1.0
    np.testing.assert_allclose(g.std(axis=0), [1e-4, 2e-4], rtol=0.02)  # m
    u = add_reading_noise(x, WireNoise(linearity=5e-4), rng) - 1.0
    assert np.abs(u).max() <= 5e-4
    np.testing.assert_allclose(u.std(axis=0), 5e-4 / np.sqrt(3), rtol=0.02)  # m
    np.testing.assert_allclose(
        WireNoise(sigma=1e-4, linearity=5e-4).sigma_per_wire(2),
        np.sqrt(1e-8 + 25e-8 / 3),
        rtol=1e-12,
    )


def test_quantisation_rounds_to_the_resolution_and_keeps_missing_readings():
    x = np.array([[1.00004, np.nan], [0.99996, 2.00006]])
    np.testing.assert_allclose(quantise(x, 1e-4), [[1.0, np.nan], [1.0, 2.0001]], atol=1e-12)  # m
    noisy = add_reading_noise(x, WireNoise(sigma=1e-5, resolution=1e-4), np.random.default_rng(0))
    assert np.isnan(noisy[0, 1])


def test_same_seed_gives_the_same_noise():
    x = np.ones((5, 3))
    n = WireNoise(sigma=1e-4, linearity=1e-4)
    a = add_reading_noise(x, n, np.random.default_rng(9))
    b = add_reading_noise(x, n, np.random.default_rng(9))
    np.testing.assert_array_equal(a, b)


def test_averaging_repeats_divides_the_repeatability_variance():
    rng = np.random.default_rng(3)
    rig = rig_1d()
    p = np.tile([[1.0, 0.0, 0.0]], (20000, 1))  # on the axis: the gradient is a unit vector
    one = simulate_readings(rig, p, repeatability=1e-3, n_repeats=1, rng=rng)[:, 0]
    five = simulate_readings(rig, p, repeatability=1e-3, n_repeats=5, rng=rng)[:, 0]
    np.testing.assert_allclose(one.var(), 1e-6 / 5, rtol=0.05)  # m², R²/5
    np.testing.assert_allclose(five.var(), 1e-6 / 25, rtol=0.05)  # m², averaged over 5


def test_multiplexed_routings_see_independent_repeatability_draws():
    rng = np.random.default_rng(4)
    p = np.tile([[1.6, 0.0, 0.0]], (20000, 1))
    for rig, correlated in (
        (rig_3wire(1.0, R, rig2base=(1.6, 0, -1.3, 0, 0, 0)), True),
        (rig_multiplexed(0.6, R, rig2base=(1.6, 0, -1.3, 0, 0, 0)), False),
    ):
        x = simulate_readings(rig, p, repeatability=1e-3, rng=rng)
        corr = np.corrcoef(x.T)[0, 1]
        assert (abs(corr) > 0.3) if correlated else (abs(corr) < 0.05)


def test_simulation_without_errors_returns_the_exact_readings():
    rig = rig_3wire(1.0, R)
    p = np.array([[0.1, 0.2, 1.0], [0.5, -0.3, 1.5]])
    np.testing.assert_allclose(
        simulate_readings(rig, p, rng=np.random.default_rng(0)), rig_readings(rig, p), atol=0
    )


def test_rig_errors_change_offsets_scales_and_radii():
    rig = rig_3wire(1.0, R)
    true = rig_with_errors(rig, offset=[1e-3, 0, 0], scale=[0, 1e-3, 0], radius=[0, 0, 2e-3])
    p = np.array([[0.1, 0.2, 1.0]])
    exact = rig_readings(rig, p)[0]
    got = rig_readings(true, p)[0]
    np.testing.assert_allclose(got[0] - exact[0], 1e-3, atol=1e-15)  # m
    np.testing.assert_allclose(got[1], exact[1] * 1.001, atol=1e-15)  # m
    assert true.wires[2].radius == pytest.approx(R + 2e-3, abs=1e-15)
    a = draw_rig_errors(rig, offset_sigma=1e-3, rng=np.random.default_rng(5))
    b = draw_rig_errors(rig, offset_sigma=1e-3, rng=np.random.default_rng(5))
    assert a == b and a != rig


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"sigma": -1.0}, r"noise sigma: expected finite values >= 0"),
        ({"linearity": float("nan")}, r"noise linearity"),
        ({"resolution": -1e-3}, r"noise resolution: expected a number >= 0"),
    ],
)
def test_noise_model_rejects_bad_values(kwargs, message):
    with pytest.raises(ModelError, match=message):
        WireNoise(**kwargs)


def test_noise_and_sampling_reject_bad_shapes():
    with pytest.raises(DataError, match=r"noise sigma: expected one value or 3"):
        add_reading_noise(np.ones((2, 3)), WireNoise(sigma=(1.0, 2.0)))
    with pytest.raises(DataError, match=r"radius: expected a number >= 0"):
        points_in_sphere(np.zeros((1, 3)), -1.0)
    with pytest.raises(DataError, match=r"n_repeats: expected a whole number >= 1"):
        simulate_readings(rig_1d(), np.zeros((1, 3)), n_repeats=0)
