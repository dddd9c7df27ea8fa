"""Point measurement systems: laser tracker and located wire points in the same form."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.geometry import transform_from_pose
from wirecal.measurement import (
    PointSystem,
    laser_tracker,
    locate,
    rig_3wire,
    rig_point_system,
    rig_readings,
)

POSE = (3.0, -1.0, 0.2, 0.1, -0.2, 2.5)


def test_tracker_maps_base_points_into_its_frame_with_tracker2base():
    rng = np.random.default_rng(1)
    tracker = laser_tracker(POSE)
    p = rng.uniform(-2, 2, (20, 3))
    t = transform_from_pose(POSE)
    expected = (p - t[:3, 3]) @ t[:3, :3]
    np.testing.assert_allclose(tracker.to_frame(p), expected, atol=1e-12)  # m
    np.testing.assert_allclose(tracker.to_base(tracker.to_frame(p)), p, atol=1e-12)  # m
    assert tracker.parameter_names == tuple(
        f"tracker.{f}" for f in ("x", "y", "z", "rx", "ry", "rz")
    )


def test_tracker_jacobians_match_central_differences():
    rng = np.random.default_rng(2)
    tracker = laser_tracker(POSE)
    p = rng.uniform(-2, 2, (10, 3))
    _, d_point, d_place = tracker.jacobians(p)
    h = 1e-6
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd = (
            laser_tracker(np.add(POSE, e)).to_frame(p)
            - laser_tracker(np.subtract(POSE, e)).to_frame(p)
        ) / (2 * h)
        np.testing.assert_allclose(d_place[..., j], fd, atol=1e-8)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (tracker.to_frame(p + e) - tracker.to_frame(p - e)) / (2 * h)
        np.testing.assert_allclose(d_point[..., j], fd, atol=1e-8)


def test_located_wire_points_are_a_point_system_in_the_rig_frame():
    rig = rig_3wire(1.0, 0.015, rig2base=(1.6, 0.0, -1.3, 0.0, 0.0, 0.3))
    p = np.array([[1.2, 0.3, 0.1], [2.0, -0.5, 0.6]])
    system = rig_point_system(rig)
    located = locate(rig, rig_readings(rig, p))
    np.testing.assert_allclose(system.to_frame(p), located.points_in_rig, atol=1e-9)  # m
    assert system.parameter_names[0] == "rig.x"


def test_tracker_noise_has_the_stated_sigma():
    tracker = laser_tracker(sigma=15e-6)
    p = np.zeros((20000, 3))
    m = tracker.measure(p, np.random.default_rng(3))
    np.testing.assert_allclose(m.std(axis=0), 15e-6, rtol=0.03)  # m


def test_point_system_rejects_bad_placement_and_points():
    with pytest.raises(
        ModelError, match=r"frame2base \[x, y, z, rx, ry, rz\]: expected shape \(6,\)"
    ):
        PointSystem("t", (0.0, 0.0))
    with pytest.raises(ModelError, match=r"sigma: expected a number >= 0"):
        PointSystem("t", sigma=-1.0)
    with pytest.raises(DataError, match=r"expected shape \(n_points, 3\)"):
        laser_tracker().to_frame(np.zeros(4))
