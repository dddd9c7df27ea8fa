"""Many-point error statistics against cases worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.evaluation import (
    distance_error_stats,
    distance_errors,
    error_stats,
    pair_indices,
    position_error_stats,
    position_errors,
)

MM = 1e-3


def test_error_stats_match_hand_arithmetic():
    # e = 1, 2, 3, 4, 10 mm: max 10; mean 20/5 = 4; deviations −3, −2, −1, 0, 6 → squares
    # 9 + 4 + 1 + 0 + 36 = 50, /(n−1) = 12.5 → std = sqrt(12.5); rms = sqrt((1+4+9+16+100)/5)
    # = sqrt(26); p95 (linear): rank 0.95·(5−1) = 3.8 → 4 + 0.8·(10 − 4) = 8.8.
    s = error_stats(np.array([1.0, 2, 3, 4, 10]) * MM)
    np.testing.assert_allclose(s.max, 10 * MM, atol=1e-15)  # m
    np.testing.assert_allclose(s.mean, 4 * MM, atol=1e-15)  # m
    np.testing.assert_allclose(s.std, np.sqrt(12.5) * MM, atol=1e-15)  # m
    np.testing.assert_allclose(s.rms, np.sqrt(26) * MM, atol=1e-15)  # m
    np.testing.assert_allclose(s.p95, 8.8 * MM, atol=1e-15)  # m
    assert s.n == 5


def test_as_mm_dict_gives_millimetres():
    d = error_stats(np.array([1.0, 3.0]) * MM).as_mm_dict()
    # mean 2, std sqrt(((1−2)² + (3−2)²)/1) = sqrt(2), rms sqrt((1 + 9)/2) = sqrt(5),
    # p95: rank 0.95 → 1 + 0.95·2 = 2.9.
    expected = {"max_mm": 3.0, "mean_mm": 2.0, "std_mm": np.sqrt(2), "rms_mm": np.sqrt(5)}
    for key, value in expected.items():
        np.testing.assert_allclose(d[key], value, atol=1e-12)  # mm
    np.testing.assert_allclose(d["p95_mm"], 2.9, atol=1e-12)  # mm
    assert d["n"] == 2


def test_position_errors_are_euclidean_distances():
    # (3, 4, 0) − 0 → 5; (0, 0, 1) − (0, 0, 3) → 2; (1, 1, 1) − (0, 0, 0) → sqrt(3).
    model = np.array([[0.0, 0, 0], [0, 0, 3], [0, 0, 0]])
    measured = np.array([[3.0, 4, 0], [0, 0, 1], [1, 1, 1]])
    np.testing.assert_allclose(position_errors(model, measured), [5, 2, np.sqrt(3)], atol=1e-15)
    s = position_error_stats(model, measured)
    np.testing.assert_allclose(s.mean, (7 + np.sqrt(3)) / 3, atol=1e-15)  # m
    np.testing.assert_allclose(s.max, 5.0, atol=1e-15)  # m


def test_distance_errors_over_consecutive_and_all_pairs():
    # Model (0,0,0), (1,0,0), (1,1,0): L01 = 1, L12 = 1, L02 = sqrt(2).
    # Measured, in another frame (shifted by 5 in z and scaled ×2): L_m = 2, 2, 2 sqrt(2).
    # ΔL = L_m − L: consecutive 1, 1; all pairs (0,1), (0,2), (1,2): 1, sqrt(2), 1.
    model = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    measured = 2 * model + [0, 0, 5]
    np.testing.assert_allclose(distance_errors(model, measured), [1, 1], atol=1e-15)  # m
    np.testing.assert_allclose(
        distance_errors(model, measured, "all"), [1, np.sqrt(2), 1], atol=1e-15
    )  # m
    s = distance_error_stats(model, -measured, pairs="all")
    np.testing.assert_allclose(s.mean, (2 + np.sqrt(2)) / 3, atol=1e-15)  # m
    np.testing.assert_allclose(s.max, np.sqrt(2), atol=1e-15)  # m


def test_distance_error_stats_are_of_absolute_errors():
    # Model distances 2, 2; measured 1, 3: ΔL = −1, +1 → |ΔL| = 1, 1 → mean 1, std 0.
    model = np.array([[0.0, 0, 0], [2, 0, 0], [4, 0, 0]])
    measured = np.array([[0.0, 0, 0], [1, 0, 0], [4, 0, 0]])
    s = distance_error_stats(model, measured)
    np.testing.assert_allclose([s.mean, s.std], [1.0, 0.0], atol=1e-15)  # m


def test_pair_indices_enumerate_the_pairs():
    i, k = pair_indices(4, "all")
    assert list(zip(i.tolist(), k.tolist(), strict=True)) == [
        (0, 1),
        (0, 2),
        (0, 3),
        (1, 2),
        (1, 3),
        (2, 3),
    ]
    i, k = pair_indices(3)
    assert (i.tolist(), k.tolist()) == ([0, 1], [1, 2])


def test_unknown_pairs_option_is_rejected():
    with pytest.raises(DataError, match="pairs: expected 'consecutive' or 'all', got 'some'"):
        pair_indices(3, "some")  # type: ignore[arg-type]


def test_error_stats_need_two_values():
    with pytest.raises(DataError, match="need at least 2 values for the sample std, got 1"):
        error_stats([1.0])


def test_error_stats_reject_two_dimensional_input():
    with pytest.raises(DataError, match=r"errors: expected shape \(n,\), got shape \(2, 2\)"):
        error_stats(np.zeros((2, 2)))


def test_error_stats_name_a_non_finite_row():
    with pytest.raises(DataError, match=r"errors: entry 1 is not finite"):
        error_stats([1.0, np.nan, 2.0])


def test_position_errors_reject_mismatched_shapes():
    with pytest.raises(DataError, match=r"same shape, got \(2, 3\) and \(3, 3\)"):
        position_errors(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(DataError, match=r"measured: expected shape \(n_points, 3\)"):
        position_errors(np.zeros((2, 3)), np.zeros((2, 2)))
