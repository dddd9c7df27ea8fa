"""Candidate poses: within the axis limits and measurable by the rig."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal import DataError
from wirecal.io import load_rig, load_robot
from wirecal.kinematics import tcp_positions
from wirecal.measurement import rig_1d, rig_readings
from wirecal.planning import MeasurableLimits, candidate_poses, measurable


@pytest.fixture(scope="module")
def se4300():
    return load_robot("se4300")


def test_three_wire_candidates_are_within_limits_in_range_clear_and_above_the_rig(se4300):
    rig = load_rig("paper-3wire")
    c = candidate_poses(se4300, rig, 400, np.random.default_rng(0))
    assert c.q.shape == (400, 4) and np.all(se4300.within_limits(c.q))
    np.testing.assert_allclose(c.tcp, tcp_positions(se4300, c.q), atol=1e-12)  # [m]
    readings = rig_readings(rig, c.tcp)
    assert np.all(readings <= 5.0) and np.all(readings >= 0.0)  # the 5 m stroke
    p_rig = rig.to_rig(c.tcp)
    assert np.all(p_rig[:, 2] >= 0.2)  # declared side +z, 0.2 m above the plane
    anchors = np.array([w.anchor for w in rig.wires])
    assert np.linalg.norm(p_rig[:, None] - anchors[None], axis=-1).min() >= 0.3
    assert 0 < c.n / c.n_drawn <= 1


def test_a_shorter_stroke_keeps_only_poses_with_every_reading_inside_it(se4300):
    rig = load_rig("paper-3wire")
    short = type(rig)(rig.name, rig.wires, rig.rig2base, rig.side, (0.0, 2.8))
    c = candidate_poses(se4300, short, 200, np.random.default_rng(1))
    assert np.all(rig_readings(rig, c.tcp) <= 2.8)


def test_wrap_limits_reject_a_target_on_the_swivel_axis_and_keep_one_off_it():
    rig = rig_1d((2.0, 0.0, 0.0), axis=(-1.0, 0.0, 0.0), radius=0.015)
    # on the axis in front of the pulley the wire does not wrap (φ = 0 < 2°);
    # at (1, 0, 0.5) it leaves at atan(0.5/1) ≈ 27° from the axis
    ok = measurable(rig, np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.5]]))
    assert ok.tolist() == [False, True]
    wide = MeasurableLimits(wrap_limits=(0.0, np.deg2rad(20.0)))
    assert measurable(rig, np.array([[1.0, 0.0, 0.5]]), wide).tolist() == [False]


def test_targets_close_to_the_pulley_are_rejected():
    rig = rig_1d((2.0, 0.0, 0.0), axis=(-1.0, 0.0, 0.0), radius=0.015)
    ok = measurable(rig, np.array([[1.8, 0.0, 0.1], [1.0, 0.0, 0.5]]))
    assert ok.tolist() == [False, True]  # 0.22 m < min_distance 0.3 m


def test_without_a_rig_every_drawn_pose_is_a_candidate(se4300):
    c = candidate_poses(se4300, None, 50, np.random.default_rng(2))
    assert c.n == 50 and c.n_drawn == 50


def test_an_unreachable_rig_reports_how_few_poses_it_found(se4300):
    rig = rig_1d((20.0, 0.0, 0.0), reading_range=(0.0, 5.0))
    with pytest.raises(DataError, match=r"only 0 of 10 candidate poses are measurable"):
        candidate_poses(se4300, rig, 10, np.random.default_rng(0), max_draws=2000)


def test_bad_limits_and_counts_are_rejected(se4300):
    with pytest.raises(DataError, match="wrap limits: expected 0 <= min < max"):
        MeasurableLimits(wrap_limits=(1.0, 0.5))
    with pytest.raises(DataError, match=r"min_distance: expected a number >= 0 \[m\]"):
        MeasurableLimits(min_distance=-1.0)
    with pytest.raises(
        DataError, match=r"n \(number of candidates\): expected a whole number >= 1"
    ):
        candidate_poses(se4300, None, 0)
    with pytest.raises(DataError, match=r"ranges: expected shape \(4, 2\)"):
        candidate_poses(se4300, None, 5, ranges=np.zeros((3, 2)))
