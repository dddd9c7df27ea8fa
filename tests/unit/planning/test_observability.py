"""Observability indices O1–O5 on small hand-checkable matrices (DESIGN.md section 4)."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal import DataError
from wirecal.planning import indices_from_eigenvalues, observability_indices


def test_indices_of_a_diagonal_jacobian_match_their_definitions_by_hand():
    # singular values 3, 2, 1 and m = 3 rows
    o = observability_indices(np.diag([3.0, 2.0, 1.0]))
    np.testing.assert_allclose(o.O1, 6.0 ** (1 / 3) / np.sqrt(3.0), atol=1e-12)  # [1/unit]
    np.testing.assert_allclose(o.O2, 1.0 / 3.0, atol=1e-12)
    np.testing.assert_allclose(o.O3, 1.0, atol=1e-12)
    np.testing.assert_allclose(o.O4, 1.0 / 3.0, atol=1e-12)
    np.testing.assert_allclose(o.O5, 6.0 / 11.0, atol=1e-12)  # 1 / (1/3 + 1/2 + 1)


def test_indices_ignore_an_orthogonal_mixing_of_rows_and_count_every_row():
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    rows = np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])
    j = rows @ np.array([[2.0, 0.0], [0.0, 0.5], [0.0, 0.0], [0.0, 0.0]])  # σ = 2, 0.5; m = 4
    o = observability_indices(j)
    np.testing.assert_allclose(o.singular_values, [2.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(o.O1, 1.0 / 2.0, atol=1e-12)  # √(2·0.5)/√4
    np.testing.assert_allclose(o.O4, 0.125, atol=1e-12)  # 0.5²/2
    np.testing.assert_allclose(o.O5, 0.4, atol=1e-12)  # 1/(0.5 + 2)


def test_a_rank_deficient_jacobian_has_all_indices_zero():
    o = observability_indices([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]])
    np.testing.assert_allclose(list(o.as_dict().values()), 0.0, atol=1e-7)


def test_fewer_rows_than_parameters_counts_as_rank_deficient():
    o = observability_indices([[1.0, 0.0, 0.0]])
    assert o.O3 == 0.0 and o.O1 == 0.0


def test_batched_eigenvalue_form_equals_the_singular_value_form():
    # eigenvalues of JᵀJ are σ²: 9, 4, 1 in any order, m = 3
    batch = indices_from_eigenvalues([[1.0, 9.0, 4.0], [4.0, 4.0, 4.0]], [3, 5])
    np.testing.assert_allclose(batch[0, 2], 1.0, atol=1e-12)  # O3 = σ_min
    np.testing.assert_allclose(batch[1], [2 / np.sqrt(5), 1.0, 2.0, 2.0, 2 / 3], atol=1e-12)


def test_indices_can_be_read_by_name():
    o = observability_indices(np.eye(2))
    assert o["O3"] == 1.0
    with pytest.raises(DataError, match="index must be one of O1, O2"):
        o["O7"]


def test_bad_jacobians_are_rejected_with_their_shape():
    with pytest.raises(DataError, match=r"expected shape \(m, L\).*got shape \(3,\)"):
        observability_indices(np.ones(3))
    with pytest.raises(DataError, match="finite"):
        observability_indices([[np.nan, 1.0]])
