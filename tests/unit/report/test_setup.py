"""Set-up geometry of the report: robot polylines, TCPs and rig anchors, against hand-derived
positions of the SE4300 DH table (Luo et al. 2017, Table 3) [mm]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wirecal import DataError
from wirecal.io import load_robot, robot_to_dict
from wirecal.report import drawn_pose_indices, rig_anchors_in_base, setup_geometry

S42, C42 = math.sin(math.radians(42.0)), math.cos(math.radians(42.0))


def _se4300_chain_at_zero() -> np.ndarray:
    """Joint origins of the SE4300 at q = 0 [mm], derived by hand: j1 (a = 390) along x;
    θ2 = −90° turns the upper arm vertical (a = 1220); θ3 = 138° points the forearm 42° below
    horizontal forward (a = 1300); the passive j4 keeps the end link horizontal (a = 225);
    d5 = −160 goes down along z4 = +z."""
    o1 = (390.0, 0.0, 0.0)
    o2 = (390.0, 0.0, 1220.0)
    o3 = (390.0 + 1300.0 * S42, 0.0, 1220.0 - 1300.0 * C42)
    o4 = (o3[0] + 225.0, 0.0, o3[2])
    o5 = (o4[0], 0.0, o4[2] - 160.0)
    return np.array([(0.0, 0.0, 0.0), o1, o2, o3, o4, o5, o5])


def _data(q_deg, rig=None) -> dict:
    d = {"nominal_robot": robot_to_dict(load_robot("se4300")), "calibration_axes_deg": q_deg}
    if rig is not None:
        d["rig"] = rig
    return d


def test_drawn_poses_spread_evenly_from_first_to_last():
    # linspace(0, 19, 4) = 0, 6.33, 12.67, 19 rounded by hand
    np.testing.assert_array_equal(drawn_pose_indices(20, 4), [0, 6, 13, 19])
    np.testing.assert_array_equal(drawn_pose_indices(3, 10), [0, 1, 2])
    assert drawn_pose_indices(0, 4).size == 0


def test_robot_polyline_runs_through_the_hand_derived_joint_origins():
    g = setup_geometry(_data([[0.0, 0.0, 0.0, 0.0], [90.0, 0.0, 0.0, 0.0]]), n_drawn=2)
    expected = _se4300_chain_at_zero()
    np.testing.assert_allclose(g.chains[0], expected, atol=1e-6)  # [mm]
    # q1 = 90° turns the whole arm about the base z axis: (x, y, z) -> (-y, x, z)
    turned = np.stack([-expected[:, 1], expected[:, 0], expected[:, 2]], axis=1)
    np.testing.assert_allclose(g.chains[1], turned, atol=1e-6)  # [mm]
    np.testing.assert_allclose(
        g.tcp[0], [390.0 + 1300.0 * S42 + 225.0, 0.0, 1220.0 - 1300.0 * C42 - 160.0], atol=1e-6
    )  # [mm]
    np.testing.assert_array_equal(g.drawn, [0, 1])
    assert g.anchors.shape == (0, 3) and g.rig_origin is None


def test_rig_anchors_are_placed_by_trans_rz_ry_rx():
    # Rz(90°) maps the rig x axis onto base y: anchor (100, 0, 0) -> (1000, 100, 0)
    rig = {
        "placement": [1000.0, 0.0, 0.0, 0.0, 0.0, 90.0],
        "wires": [{"name": "w1", "anchor": [100.0, 0.0, 0.0]}],
    }
    anchors, origin = rig_anchors_in_base(rig)
    np.testing.assert_allclose(anchors, [[1000.0, 100.0, 0.0]], atol=1e-9)  # [mm]
    np.testing.assert_allclose(origin, [1000.0, 0.0, 0.0], atol=1e-9)  # [mm]
    # Rx(90°) maps rig y onto base z; rx is applied first, then ry, then rz
    rig = {
        "placement": [0.0, 0.0, 500.0, 90.0, 0.0, 0.0],
        "wires": [{"anchor": [0.0, 100.0, 0.0]}, {"anchor": [10.0, 0.0, 0.0]}],
    }
    anchors, _ = rig_anchors_in_base(rig)
    np.testing.assert_allclose(anchors, [[0.0, 0.0, 600.0], [10.0, 0.0, 500.0]], atol=1e-9)
    # Rz(90°)·Rx(90°): y -> z (by Rx) stays z under Rz; x -> x (by Rx) -> y (by Rz)
    rig = {
        "placement": [0.0, 0.0, 0.0, 90.0, 0.0, 90.0],
        "wires": [{"anchor": [0.0, 1.0, 0.0]}, {"anchor": [1.0, 0.0, 0.0]}],
    }
    anchors, _ = rig_anchors_in_base(rig)
    np.testing.assert_allclose(anchors, [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], atol=1e-12)


def test_setup_with_a_rig_block_names_its_wires():
    rig = {
        "name": "one-wire",
        "placement": [2000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        "wires": [{"name": "w1", "anchor": [0.0, 0.0, 15.0]}],
    }
    g = setup_geometry(_data([[0.0, 0.0, 0.0, 0.0]], rig), n_drawn=3)
    assert g.wire_names == ("w1",) and g.rig_name == "one-wire"
    np.testing.assert_allclose(g.anchors, [[2000.0, 0.0, 15.0]], atol=1e-9)  # [mm]
    np.testing.assert_allclose(g.rig_origin, [2000.0, 0.0, 0.0], atol=1e-9)  # [mm]


def test_setup_is_skipped_without_a_robot_or_poses():
    assert setup_geometry({"calibration_axes_deg": [[0, 0, 0, 0]]}) is None
    assert setup_geometry({"nominal_robot": robot_to_dict(load_robot("se4300"))}) is None


@pytest.mark.parametrize(
    ("rig", "match"),
    [
        ({"placement": [0, 0, 0, 0, 0]}, r"rig\.placement: expected 6 finite numbers"),
        ({"placement": [0, 0, 0, 0, 0, "x"]}, r"rig\.placement: expected 6 finite numbers"),
        ({"wires": {"w1": 1}}, r"rig\.wires: expected a list, got dict"),
        (
            {"wires": [{"anchor": [0, 0, 0]}, {"anchor": [0, 0]}]},
            r"rig\.wires\[1\]\.anchor: expected 3 finite numbers, got \[0, 0\]",
        ),
        ({"wires": ["w1"]}, r"rig\.wires\[0\]: expected a mapping, got str"),
        ([1, 2], r"rig: expected a mapping, got list"),
    ],
)
def test_malformed_rig_blocks_are_one_line_data_errors(rig, match):
    with pytest.raises(DataError, match=match):
        setup_geometry(_data([[0.0, 0.0, 0.0, 0.0]], rig))


def test_axis_table_of_the_wrong_shape_is_a_data_error():
    with pytest.raises(
        DataError,
        match=r"calibration_axes_deg: expected shape \(n_poses, 4\), "
        r"got \(1, 3\)",
    ):
        setup_geometry(_data([[0.0, 0.0, 0.0]]))
    with pytest.raises(DataError, match="calibration_axes_deg: expected a table of numbers"):
        setup_geometry(_data([["a", 0.0, 0.0, 0.0]]))


def test_a_tracker_result_places_the_tracker_at_its_frame_and_draws_no_wire():
    data = _data([[0.0, 0.0, 0.0, 0.0]])
    data["parameters"] = [
        {"name": "j1.a", "unit": "mm", "value": 390.0},
        {"name": "rig.x", "unit": "mm", "value": 2000.0},
        {"name": "rig.y", "unit": "mm", "value": 500.0},
        {"name": "rig.z", "unit": "mm", "value": -300.0},
        {"name": "rig.rz", "unit": "deg", "value": 30.0},
    ]
    g = setup_geometry(data)
    np.testing.assert_allclose(g.tracker, [2000.0, 500.0, -300.0], atol=1e-9)  # [mm]
    assert g.anchors.shape == (0, 3) and g.wire_names == () and g.rig_origin is None
    # with a rig block the instrument is the rig: anchors, and no tracker
    data["rig"] = {"placement": [2000.0, 0, 0, 0, 0, 0], "wires": [{"anchor": [0, 0, 0]}]}
    g = setup_geometry(data)
    assert g.tracker is None and g.anchors.shape == (1, 3)
