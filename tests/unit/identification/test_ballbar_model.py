"""The readings residual model (``WireModel``) through the measurement-system protocol: a
telescoping ball-bar on the SE4300 recovers a known truth noise-free to 1e-9, its Jacobian
matches central differences, ``point-distance`` accepts it, and on a point system (laser
tracker) the same model is the ``position`` model.

Ball-bar ties, derived by hand: a distance to a fixed pivot is blind to a translation of the
TCP cloud and the pivot together — along z0 that is j1.d (``Rz(θ) Tz(d + δ) = Tz(δ) Rz(θ)
Tz(d)``), so j1.d enters only as ``bar.pivot.z − j1.d`` and the pivot's side is identified —
and to a turn of both about z0, which is j1.theta with the pivot turned. Other ties (j4.theta
with the tool and the pivot height on the palletizer) hold only to first order, so the truth
moves the parameters the data identify (the base set of the nominal poses) plus j1.d, whose
tie is exact: the expected values then follow exactly from the reported combinations.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from ident_cases import perturbed, random_poses, se4300

from wirecal.geometry import transform_from_pose
from wirecal.identification import PositionModel, WireModel, build_model, calibrate
from wirecal.kinematics import robot_layout, tcp_positions
from wirecal.measurement import BallBar, laser_tracker

PARAM_ATOL = 1e-9  # [m or rad]
FD_STEP = 1e-6
JAC_ATOL = 1e-8
N_POSES = 80

NOMINAL = se4300()
BAR = BallBar("ballbar", pivot=(1.5, 0.0, 0.0), reading_range=(0.3, 3.0))


@cache
def truth_errors() -> tuple[str, ...]:
    """The robot parameters the ball-bar identifies on these poses, and j1.d."""
    q = poses(np.random.default_rng(11))
    model = build_model(
        "wire", NOMINAL, q, readings=BAR.readings(tcp_positions(NOMINAL, q)), rig=BAR
    )
    ident = calibrate(model).identified_names
    return (*(n for n in ident if n in robot_layout(NOMINAL)), "j1.d")


def truth(seed: int = 11):
    rng = np.random.default_rng(seed)
    q = poses(rng)
    robot = perturbed(NOMINAL, truth_errors(), rng)
    bar = BAR.with_parameters(BAR.parameter_values() + np.array([1e-3, -2e-3, 1.5e-3, 0.4e-3, 0]))
    return robot, bar, q, rng


def poses(rng, n=N_POSES):
    q = random_poses(NOMINAL.limits, 4 * n, rng)
    ok = BAR.measurable(tcp_positions(NOMINAL, q), margin=0.05)
    return q[ok][:n]


def expected_from_combinations(result, x_true):
    """The truth seen through the identifiable set: each fixed parameter's error added to
    the identified parameters it enters with (``fixed.combination``)."""
    layout, x_nom = result.layout, result.model.x0
    expected = x_true.copy()
    for fixed in result.identifiability.fixed:
        k = layout.index(fixed.name)
        for name, c in fixed.combination.items():
            expected[layout.index(name)] += c * (x_true[k] - x_nom[k])
    return expected


def fit_noise_free():
    true_robot, true_bar, q, _ = truth()
    readings = true_bar.readings(tcp_positions(true_robot, q))
    model = build_model("wire", NOMINAL, q, readings=readings, rig=BAR)
    result = calibrate(model, method="lm")
    x_true = np.concatenate([true_robot.parameter_vector(), true_bar.parameter_values()])
    return model, result, x_true


def test_ballbar_recovers_the_known_truth_noise_free_to_1e_9():
    model, result, x_true = fit_noise_free()
    assert isinstance(model, WireModel) and model.rig is BAR
    assert result.success, result.message
    assert result.before.rms > 1e-4  # [m]: the errors are visible
    assert result.after.max_abs < 1e-10  # [m]
    ident = result.identifiability.identifiable
    names = result.identified_names
    for name in ("bar.pivot.x", "bar.pivot.y", "bar.pivot.z", "bar.offset"):
        assert name in names, name
    assert "j1.d" not in names  # it trades with bar.pivot.z; the pivot's side is identified
    fixed = {f.name: f.combination for f in result.identifiability.fixed}
    assert fixed["j1.d"] == pytest.approx({"bar.pivot.z": -1.0})
    expected = expected_from_combinations(result, x_true)
    np.testing.assert_allclose(
        result.x[ident], expected[ident], rtol=0, atol=PARAM_ATOL, err_msg=str(names)
    )  # [m, rad]
    np.testing.assert_array_equal(result.x[~ident], model.x0[~ident])


def test_identified_bar_sees_the_true_distances_on_new_poses():
    model, result, _ = fit_noise_free()
    true_robot, true_bar, _, _ = truth()
    q_val = poses(np.random.default_rng(99), 200)
    seen = model.rig_at(result.x).readings(tcp_positions(result.robot, q_val))
    np.testing.assert_allclose(
        seen, true_bar.readings(tcp_positions(true_robot, q_val)), rtol=0, atol=1e-9
    )  # [m]


def test_ballbar_model_jacobian_matches_central_differences_off_nominal():
    true_robot, true_bar, q, rng = truth(12)
    q = q[:30]
    model = WireModel.build(NOMINAL, q, true_bar.readings(tcp_positions(true_robot, q)), BAR)
    step = np.where(model.layout.is_angle(), 5e-3, 5e-3)
    x = model.x0 + rng.normal(size=model.x0.shape) * step
    analytic = model.jacobian(x)
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = FD_STEP
        cols.append((model.residuals(x + e) - model.residuals(x - e)) / (2 * FD_STEP))
    np.testing.assert_allclose(analytic, np.stack(cols, axis=1), rtol=0, atol=JAC_ATOL)


def test_point_distance_takes_the_ballbar_with_j1_theta_fixed():
    true_robot, true_bar, q, _ = truth()
    readings = true_bar.readings(tcp_positions(true_robot, q))
    model = build_model("point-distance", NOMINAL, q, readings=readings, rig=BAR)
    assert "j1.theta" in model.default_fix and "bar.pivot.*" in model.default_free
    assert model.frame_names == ("bar.pivot.x", "bar.pivot.y", "bar.pivot.z")
    result = calibrate(model, method="lm")
    assert result.after.max_abs < 1e-10  # [m]
    # a measured base: the pivot stays as given, the robot's base.x|y|z is freed instead
    measured = build_model(
        "point-distance", NOMINAL, q, readings=readings, rig=BAR, base="measured"
    )
    res_m = calibrate(measured, method="lm")
    assert not set(res_m.identified_names) & {"bar.pivot.x", "bar.pivot.y", "bar.pivot.z"}
    assert {"base.x", "base.y", "base.z"} <= set(res_m.identified_names)
    assert "j1.d" not in res_m.identified_names  # base.z ≡ j1.d: the base carries it
    assert res_m.after.max_abs < 1e-10  # [m]


def test_frame_motion_of_a_pivot_is_its_shift_and_its_tcp_columns_are_minus_one():
    model, result, _ = fit_noise_free()
    idx = [model.layout.index(f"bar.pivot.{c}") for c in "xyz"]
    m = model.frame_motion(result.x)
    np.testing.assert_allclose(m[:3, :3], np.eye(3), atol=0)
    np.testing.assert_allclose(m[:3, 3], model.x0[idx] - result.x[idx], atol=1e-15)
    jt = model.tcp_jacobian(result.x, model.q[:3])
    np.testing.assert_array_equal(jt[:, :, idx], np.broadcast_to(-np.eye(3), (3, 3, 3)))


def test_readings_model_on_a_point_system_is_the_position_model():
    # the tracker's readings are its x, y, z: residuals and Jacobian equal the position
    # model's (same frame parametrisation, Trans·Rz·Ry·Rx), column for column
    rng = np.random.default_rng(21)
    frame = (2.0, -0.5, 0.3, 0.05, -0.04, 1.2)
    tracker = laser_tracker(frame)
    true_robot = perturbed(NOMINAL, ("j*.a", "j*.d", "j*.alpha", "j*.theta"), rng)
    q = random_poses(NOMINAL.limits, 40, rng)
    points = tracker.readings(tcp_positions(true_robot, q))
    readings_model = WireModel.build(NOMINAL, q, points, tracker)
    position = PositionModel.build(NOMINAL, q, points, frame)
    n = len(robot_layout(NOMINAL))
    assert readings_model.layout.names[n:] == tuple(
        f"tracker.{c}" for c in "x y z rx ry rz".split()
    )
    x = position.x0 + rng.normal(size=position.x0.shape) * 1e-3
    # the position model's residuals are in the base frame, the readings model's in the
    # tracker frame: r_position = R · r_readings per pose (R of the frame at x), so the two
    # costs, fits and covariances are the same
    rot = transform_from_pose(x[n:])[:3, :3]
    r_read = readings_model.residuals(x).reshape(-1, 3)
    np.testing.assert_allclose(
        r_read @ rot.T, position.residuals(x).reshape(-1, 3), rtol=0, atol=1e-12
    )  # [m]
    # the Jacobians are R times each other where the residuals vanish (at the truth;
    # elsewhere ∂R/∂angles · r adds to the frame's columns)
    x = np.concatenate([true_robot.parameter_vector(), frame])
    assert np.abs(position.residuals(x)).max() < 1e-12
    rot = transform_from_pose(frame)[:3, :3]
    j_read = readings_model.jacobian(x).reshape(-1, 3, x.size)
    np.testing.assert_allclose(
        np.einsum("ij,njp->nip", rot, j_read),
        position.jacobian(x).reshape(-1, 3, x.size),
        rtol=0,
        atol=1e-12,
    )
