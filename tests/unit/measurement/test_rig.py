"""Wire rigs: parameter names, placement, Jacobians against finite differences, the
paper's constructors checked against hand geometry."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.geometry import transform_from_pose
from wirecal.measurement import (
    Wire,
    WireRig,
    evaluate_wires,
    rig_1d,
    rig_3wire,
    rig_jacobians,
    rig_multiplexed,
    rig_nwire,
    rig_readings,
    wire_reading,
)

R = 0.015
PLACEMENT = (1.6, 0.1, -1.3, 0.05, -0.03, 0.4)


def _points(rng, n=40):
    return rng.uniform([0.6, -1.5, -0.8], [2.6, 1.5, 1.2], (n, 3))


def test_parameter_names_follow_the_design_convention():
    rig = rig_3wire(1.0, R)
    names = rig.parameter_names
    assert names[:6] == ("rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz")
    assert names[6:14] == (
        "w1.anchor.x",
        "w1.anchor.y",
        "w1.anchor.z",
        "w1.offset",
        "w1.scale",
        "w1.axis.az",
        "w1.axis.el",
        "w1.radius",
    )
    assert len(names) == 6 + 3 * 8


def test_readings_use_the_rig_placement_as_rig2base():
    rng = np.random.default_rng(2)
    rig = rig_3wire(1.0, R, rig2base=PLACEMENT)
    p_base = _points(rng)
    base2rig = np.linalg.inv(transform_from_pose(PLACEMENT))
    p_rig = p_base @ base2rig[:3, :3].T + base2rig[:3, 3]
    expected = np.stack([wire_reading(w, p_rig) for w in rig.wires], axis=1)
    np.testing.assert_allclose(rig_readings(rig, p_base), expected, atol=1e-12)  # m


def test_point_jacobian_in_base_frame_matches_central_differences():
    rng = np.random.default_rng(4)
    rig = rig_multiplexed(0.6, R, rig2base=PLACEMENT)
    p = _points(rng)
    _, d_point, _ = rig_jacobians(rig, p)
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (rig_readings(rig, p + e) - rig_readings(rig, p - e)) / (2 * h)
        np.testing.assert_allclose(d_point[..., j], fd, atol=1e-7)  # m/m


def test_parameter_jacobian_matches_central_differences_for_every_parameter():
    rng = np.random.default_rng(5)
    rig = rig_nwire(
        [[-1.0, 0.0, 0.0], [0.5, -0.9, 0.1], [0.5, 0.9, -0.05], [0.0, 0.0, 0.4]],
        [[-1.0, 0.0, 0.0], [0.5, -0.8, 0.2], [0.4, 0.9, 0.0], [0.1, 0.2, 1.0]],
        [R, 0.02, 0.01, R],
        offsets=[0.1, 0.0, -0.05, 0.2],
        scales=[1.0, 1.001, 0.999, 1.0],
        rig2base=PLACEMENT,
    )
    p = _points(rng)
    _, _, d_params = rig_jacobians(rig, p)
    v = rig.parameter_values()
    h = 1e-6
    for j, name in enumerate(rig.parameter_names):
        e = np.zeros(v.size)
        e[j] = h
        fd = (
            rig_readings(rig.with_parameters(v + e), p)
            - rig_readings(rig.with_parameters(v - e), p)
        ) / (2 * h)
        np.testing.assert_allclose(d_params[..., j], fd, atol=1e-7, err_msg=name)


def test_paper_1d_rig_reads_distance_to_o_on_the_x_axis():
    rig = rig_1d()
    x = np.array([0.5, 1.0, 1.9])
    p = np.stack([x, np.zeros(3), np.zeros(3)], axis=1)
    np.testing.assert_allclose(rig_readings(rig, p)[:, 0], 2.0 - x, atol=1e-12)  # m
    assert rig.wires[0].radius == 0.015 and rig.rig2base[:3] == (2.0, 0.0, 0.0)


def test_three_wire_anchors_lie_at_120_degrees_on_the_circle():
    rig = rig_3wire(0.8, R)
    anchors = np.array([w.anchor for w in rig.wires])
    np.testing.assert_allclose(np.linalg.norm(anchors, axis=1), 0.8, atol=1e-12)  # m
    np.testing.assert_allclose(anchors[0], [-0.8, 0.0, 0.0], atol=1e-12)
    cos = anchors @ anchors.T / 0.64
    np.testing.assert_allclose(cos[np.triu_indices(3, 1)], -0.5, atol=1e-12)
    assert rig.occasions == (0, 0, 0)


def test_multiplexed_routing_axes_are_tangent_to_pulley_one():
    a = 0.6
    rig = rig_multiplexed(a, R, offset=0.05)
    w1 = rig.wires[0]
    assert rig.occasions == (0, 1, 2)
    assert {w.sensor for w in rig.wires} == {"s1"}
    for w in rig.wires[1:]:
        # pulley 1 plane contains its axis and Ai; its centre is r from A1 toward Ai
        d = np.array(w.anchor) - np.array(w1.anchor)
        u1 = np.array(w1.axis)
        perp = d - (d @ u1) * u1
        centre = np.array(w1.anchor) + R * perp / np.linalg.norm(perp)
        # the line through Ai along ui touches pulley 1: distance from its centre = r
        rel = centre - np.array(w.anchor)
        ui = np.array(w.axis)
        np.testing.assert_allclose(np.linalg.norm(rel - (rel @ ui) * ui), R, atol=1e-12)
        # and the fixed length A1 -> Ai in the offset is at least the straight distance
        assert w.offset - 0.05 >= np.linalg.norm(d)


def test_multiplexed_readings_equal_the_composed_wire_path():
    rng = np.random.default_rng(6)
    rig = rig_multiplexed(0.6, R)
    p = _points(rng) - np.array([1.6, 0.0, -1.3])
    w1, w12 = rig.wires[0], rig.wires[1]
    to_a2 = evaluate_wires(np.array([w12.anchor]), [w1.anchor], [w1.axis], [R], [0.0], [1.0]).raw[
        0, 0
    ]
    from_a2 = wire_reading(Wire("x", w12.anchor, w12.axis, R), p)
    np.testing.assert_allclose(rig_readings(rig, p)[:, 1], to_a2 + from_a2, atol=1e-12)  # m


def test_rig_rejects_duplicate_wire_names_and_bad_settings():
    w = Wire("w1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(ModelError, match=r"wire names must be unique"):
        WireRig("r", (w, w))
    with pytest.raises(ModelError, match=r"at least one wire"):
        WireRig("r", ())
    with pytest.raises(ModelError, match=r"side: expected '\+z' or '-z', got 'up'"):
        WireRig("r", (w,), side="up")
    with pytest.raises(ModelError, match=r"reading range must be \[min, max\]"):
        WireRig("r", (w,), reading_range=(1.0, 1.0))
    with pytest.raises(
        ModelError, match=r"rig2base \[x, y, z, rx, ry, rz\]: expected shape \(6,\)"
    ):
        WireRig("r", (w,), rig2base=(0.0, 0.0, 0.0))


def test_nwire_constructor_checks_sizes():
    with pytest.raises(
        ModelError, match=r"offsets: expected one value or 2 \(one per wire\), got \(3,\)"
    ):
        rig_nwire(np.zeros((2, 3)), [[1, 0, 0], [0, 1, 0]], R, offsets=[0, 0, 0])
    with pytest.raises(ModelError, match=r"axes: expected shape \(2, 3\), got shape \(3, 3\)"):
        rig_nwire(np.zeros((2, 3)), np.zeros((3, 3)), R)


def test_with_parameters_rejects_wrong_length_and_points_must_be_finite():
    rig = rig_3wire(1.0, R)
    with pytest.raises(DataError, match=r"parameter values: expected shape \(30,\)"):
        rig.with_parameters(np.zeros(3))
    with pytest.raises(DataError, match=r"tcp_in_base: row 1 is not finite"):
        rig_readings(rig, np.array([[0.0, 0.0, 1.0], [np.nan, 0.0, 1.0]]))
