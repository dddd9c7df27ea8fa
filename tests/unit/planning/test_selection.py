"""Pose selection: greedy start, DETMAX exchange, random and the paper's rule."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from wirecal import DataError
from wirecal.io import load_rig, load_robot
from wirecal.planning import (
    Candidates,
    DesignJacobian,
    low_sensitivity_pool,
    map_coordinates,
    observability_indices,
    rig_sensitivity,
    select_detmax,
    select_greedy,
    select_low_sensitivity,
    select_random,
)


def _design(rows: np.ndarray) -> DesignJacobian:
    b = np.asarray(rows, dtype=float)
    if b.ndim == 2:
        b = b[:, None, :]
    p = b.shape[2]
    return DesignJacobian("hand", "hand", b, tuple(f"p{i}" for i in range(p)), np.ones(p), ())


def test_exchange_finds_the_orthogonal_pair_from_a_poor_start():
    # rows (1, 0), (0, 1), (1, 1)/√2, (0.1, 0): det JᵀJ of {0, 1} is 1, of {2, 3} is 0.005
    d = _design([[1.0, 0.0], [0.0, 1.0], [1 / np.sqrt(2), 1 / np.sqrt(2)], [0.1, 0.0]])
    s = select_detmax(d, 2, "O1", start=np.array([2, 3]))
    assert sorted(s.index.tolist()) == [0, 1]
    np.testing.assert_allclose(s.value, 1 / np.sqrt(2), atol=1e-12)  # √(1·1)/√2
    assert s.converged and s.n_exchanges == 2


@pytest.mark.parametrize("criterion", ["O1", "O2", "O3", "O4", "O5"])
def test_the_chosen_set_is_a_local_optimum_under_every_single_swap(criterion):
    rng = np.random.default_rng(5)
    d = _design(rng.normal(size=(25, 2, 4)))
    s = select_detmax(d, 5, criterion)
    k = ["O1", "O2", "O3", "O4", "O5"].index(criterion)

    def value(idx):  # the index straight from the SVD of the stacked rows
        return list(observability_indices(d.blocks[idx].reshape(-1, 4)).as_dict().values())[k]

    best = value(s.index)
    np.testing.assert_allclose(best, s.value, rtol=1e-9, atol=0)
    assert s.value >= s.start_value
    others = np.setdiff1d(np.arange(25), s.index)
    for i in range(5):
        for c in others:
            trial = s.index.copy()
            trial[i] = c
            assert value(trial) <= best * (1 + 1e-4)  # the exchange's rtol


def test_d_optimal_exchange_matches_the_exhaustive_optimum_on_a_small_problem():
    rng = np.random.default_rng(11)
    d = _design(rng.normal(size=(10, 1, 3)))

    def det(idx):
        b = d.blocks[list(idx)].reshape(-1, 3)
        return np.linalg.det(b.T @ b)

    best = max(combinations(range(10), 4), key=det)
    s = select_detmax(d, 4, "O1")
    np.testing.assert_allclose(det(s.index), det(best), rtol=1e-9)


def test_greedy_picks_distinct_poses_and_spans_all_parameters():
    d = _design(np.vstack([np.eye(3), 0.1 * np.eye(3)]))
    g = select_greedy(d, 3)
    assert sorted(g.tolist()) == [0, 1, 2]


def test_random_selection_is_distinct_and_reproducible():
    a = select_random(100, 30, np.random.default_rng(4))
    assert np.unique(a).size == 30
    np.testing.assert_array_equal(a, select_random(100, 30, np.random.default_rng(4)))


def test_selection_arguments_are_checked():
    d = _design(np.eye(3))
    with pytest.raises(DataError, match="criterion must be one of O1"):
        select_detmax(d, 3, "D")
    with pytest.raises(DataError, match=r"number of poses must be in 1..3"):
        select_detmax(d, 4)
    with pytest.raises(DataError, match="choose at least 3 poses"):
        select_detmax(d, 2)
    with pytest.raises(DataError, match="3 distinct candidate indices"):
        select_detmax(d, 3, start=np.array([0, 0, 1]))
    with pytest.raises(DataError, match=r"number of poses must be in 1..5"):
        select_random(5, 6)


def test_the_papers_rule_keeps_the_low_half_of_the_beta_zero_section():
    robot = load_robot("se4300")
    rig = load_rig("paper-1d")
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.limits[:, 0], robot.limits[:, 1], size=(2000, 4))
    from wirecal.kinematics import tcp_positions

    cands = Candidates(q, tcp_positions(robot, q), 2000)
    pool = low_sensitivity_pool(cands, rig, rng=np.random.default_rng(1))
    _, beta, _ = map_coordinates(cands.tcp, np.array([1.0, 0.0]))
    section = np.abs(beta) <= np.deg2rad(20.0)
    assert np.all(section[pool])
    s = rig_sensitivity(rig, cands.tcp, rng=np.random.default_rng(1))[:, 0]
    # the same seed gives the same S; the pool is the section's half at or below its median
    np.testing.assert_allclose(pool.sum(), np.ceil(section.sum() / 2), atol=1)
    assert s[pool].max() <= np.median(s[section])
    chosen = select_low_sensitivity(cands, rig, 20, np.random.default_rng(2))
    assert np.unique(chosen).size == 20
    with pytest.raises(DataError, match="low-sensitivity candidates for 5000 poses"):
        select_low_sensitivity(cands, rig, 5000, np.random.default_rng(2))
