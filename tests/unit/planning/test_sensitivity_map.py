"""The paper's sensitivity map (S7) and its three findings (docs/sensitivity.md).

Statistics tested, for the paper's set-up (SE4300, O = (2000, 0, 0) mm, swivel axis +x,
r = 15 mm, 9 sections × 41 × 29 configurations, 10 samples in a 10 mm sphere):

1. minimum at β = 0: the β = 0 section holds both the map's minimum and the lowest 10 %
   quantile of the nine sections (not the lowest median: it passes through O);
2. S decreases with l: Spearman ρ(S, l) < −0.35 inside the β = 0 section and < −0.35 over
   the map (measured −0.47 … −0.45 and −0.48 … −0.47 over seeds 0–19);
3. S decreases with z: Spearman ρ(S, z) < −0.2 inside the β = 0 section and < −0.1 over
   the map (measured −0.29 … −0.27 and −0.17 … −0.15 over seeds 0–19).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from wirecal import DataError
from wirecal.io import load_rig, load_robot
from wirecal.planning import (
    map_coordinates,
    paper_sensitivity_rig,
    reference_direction,
    section_grid,
    sensitivity_findings,
    sensitivity_map,
)


@pytest.fixture(scope="module")
def se4300():
    return load_robot("se4300")


def test_the_section_grid_has_the_papers_10701_configurations_within_the_limits(se4300):
    q = section_grid(se4300)
    assert q.shape == (10701, 4)
    np.testing.assert_allclose(np.unique(np.rad2deg(q[:, 0])), np.arange(-160, 161, 40), atol=1e-9)
    assert np.all(se4300.within_limits(q))
    lim = np.rad2deg(se4300.limits)
    np.testing.assert_allclose(np.rad2deg(q[:, 1]).min(), lim[1, 0], atol=1e-9)  # [deg]
    np.testing.assert_allclose(np.rad2deg(q[:, 2]).max(), lim[2, 1], atol=1e-9)
    assert np.unique(q[:, 1]).size == 41 and np.unique(q[:, 2]).size == 29


def test_map_coordinates_follow_eq_8():
    l_, beta, z = map_coordinates(
        np.array([[1.0, 1.0, 0.5], [-2.0, 0.0, -1.0]]), np.array([1.0, 0])
    )
    np.testing.assert_allclose(l_, [np.sqrt(2.0), 2.0], atol=1e-12)  # [m]
    np.testing.assert_allclose(np.abs(np.rad2deg(beta)), [45.0, 180.0], atol=1e-9)  # [deg]
    np.testing.assert_allclose(z, [0.5, -1.0], atol=0)
    _, beta_y, _ = map_coordinates(np.array([[1.0, 1.0, 0.0]]), np.array([0.0, 1.0]))
    np.testing.assert_allclose(np.rad2deg(beta_y), [-45.0], atol=1e-9)


def test_beta_zero_points_from_the_base_toward_the_papers_origin_for_either_wire_direction():
    np.testing.assert_allclose(reference_direction(paper_sensitivity_rig()), [1.0, 0.0], atol=0)
    np.testing.assert_allclose(reference_direction(load_rig("paper-1d")), [1.0, 0.0], atol=0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_the_papers_three_findings_hold_on_the_full_map(se4300, seed):
    smap = sensitivity_map(se4300, paper_sensitivity_rig(), rng=np.random.default_rng(seed))
    f = sensitivity_findings(smap)
    assert smap.n == 10701 and f.n_invalid <= 1  # the grid point at the pulley itself
    assert f.beta0_section == 0.0 and f.beta0_lowest
    assert f.rho_l < -0.35 and f.rho_l_all < -0.35
    assert f.rho_z < -0.2 and f.rho_z_all < -0.1


def test_with_the_wire_arriving_from_beyond_O_the_l_trend_reverses(se4300):
    # the paper's "wrap decreases as l grows" fixes the wire direction (docs/sensitivity.md)
    smap = sensitivity_map(se4300, load_rig("paper-1d"), rng=np.random.default_rng(0))
    f = sensitivity_findings(smap)
    assert f.rho_l > 0.5


def test_the_full_map_takes_well_under_seconds(se4300):
    rig = paper_sensitivity_rig()
    t0 = time.perf_counter()
    smap = sensitivity_map(se4300, rig, rng=np.random.default_rng(0))
    assert time.perf_counter() - t0 < 2.0
    assert smap.coefficient.shape == (10701,)


def test_the_map_needs_three_axes_with_finite_limits(se4300):
    with pytest.raises(DataError, match=r"grid \(values per axis\): expected a whole number >= 2"):
        section_grid(se4300, grid=(1, 29))
    small = se4300.replace(axes=se4300.axes[:2], coupling=tuple(r[:2] for r in se4300.coupling))
    with pytest.raises(DataError, match="needs >= 3 axes"):
        section_grid(small)
