"""Issue 12/13 behaviour of the identification layer: the frame wins ties with the base, the
tool is free and identified as the tool, the measured-base option, TCP-only calibration,
per-parameter tolerances and the plausibility flags, the χ² sentence, the re-analysis after
outliers, and refusals of NaN/inf and wrong types (WirecalError subclasses).

Expected values are set by the test's own construction (the truth it simulates, hand-built
dependences), never read back from the code under test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ident_cases import MM, random_poses, ur5

from wirecal._errors import WirecalError
from wirecal.geometry import pose_from_transform, transform_from_pose
from wirecal.identification import (
    CAUSES,
    PositionModel,
    analyse_identifiability,
    build_model,
    calibrate,
    chi2_test,
    expand_tolerances,
    free_mask,
    parameter_priority,
    plausibility,
)
from wirecal.kinematics import tcp_positions

TRACKER = np.array([2.0, 0.5, -0.3, 0.0, 0.0, math.radians(30.0)])  # tracker2base [m, rad]


def _tracker_data(robot, truth, n=40, seed=3, sigma=0.0, frame=TRACKER):
    rng = np.random.default_rng(seed)
    q = random_poses(robot.limits, n, rng)
    t = transform_from_pose(frame)
    tcp = tcp_positions(truth, q) + sigma * rng.normal(size=(n, 3))
    return q, (tcp - t[:3, 3]) @ t[:3, :3]


def _with(robot, **changes):
    import dataclasses

    joints = list(robot.joints)
    for key, value in changes.items():
        k, field = key.split("_", 1)
        j = int(k[1:]) - 1
        joints[j] = dataclasses.replace(joints[j], **{field: getattr(joints[j], field) + value})
    return robot.replace(joints=tuple(joints))


def test_priority_puts_instrument_then_base_then_tool_then_joints_in_chain_order():
    model = PositionModel.build(ur5(), np.zeros((3, 6)), np.zeros((3, 3)))
    names = [model.layout.names[k] for k in parameter_priority(model.layout)]
    assert names[:6] == ["rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz"]
    assert names[6:12] == [f"base.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]
    assert names[12:15] == ["tool.x", "tool.y", "tool.z"]
    assert names[15:20] == ["j1.a", "j1.d", "j1.alpha", "j1.theta", "j1.beta"]


def test_tracker_height_and_yaw_go_to_the_frame_and_j1_stays_nominal():
    robot = ur5()
    truth = _with(robot, j2_a=1e-3, j3_alpha=1e-3, j1_d=0.8e-3, j1_theta=0.5e-3)
    q, pts = _tracker_data(robot, truth)
    result = calibrate(PositionModel.build(robot, q, pts))
    v = result.values()
    assert v["j1.d"] == robot.joints[0].d and v["j1.theta"] == robot.joints[0].theta
    # by hand: Rz(θ+δθ) Tz(d+δd) = Rz(δθ) Tz(δd) Rz(θ) Tz(d), so the frame becomes
    # Tz(−δd) Rz(−δθ) tracker2base
    expected = pose_from_transform(
        transform_from_pose([0, 0, -0.8e-3, 0, 0, 0])
        @ transform_from_pose([0, 0, 0, 0, 0, -0.5e-3])
        @ transform_from_pose(TRACKER)
    )
    frame = [v[f"rig.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")]
    np.testing.assert_allclose(frame, expected, atol=1e-9)  # [m, rad]
    np.testing.assert_allclose(v["j2.a"], robot.joints[1].a + 1e-3, atol=1e-9)  # [m]
    fixed = {f.name: f for f in result.identifiability.fixed}
    assert fixed["j1.d"].describe() == (
        "j1.d is not identifiable on its own: it enters only as rig.z − j1.d"
    )


def test_tool_is_identified_as_the_tool_and_j6_stays_nominal():
    robot = ur5()
    truth = _with(robot, j2_a=0.5e-3).replace(tool=(0.002, -0.001, 0.031))
    q, pts = _tracker_data(robot, truth)
    result = calibrate(PositionModel.build(robot, q, pts))
    v = result.values()
    np.testing.assert_allclose([v["tool.x"], v["tool.y"], v["tool.z"]], truth.tool, atol=1e-9)
    assert v["j6.d"] == robot.joints[5].d and v["j6.a"] == robot.joints[5].a


@pytest.mark.parametrize("kind", ["position", "distance", "wire", "point-distance"])
def test_every_model_frees_the_tool_by_default(kind):
    from wirecal.measurement import rig_readings
    from wirecal.simulation import paper_rigs

    robot = ur5()
    q = random_poses(np.tile([-np.pi, np.pi], (6, 1)), 40, np.random.default_rng(4))
    rig = paper_rigs()["paper-1d" if kind == "point-distance" else "paper-3wire"]
    tcp = tcp_positions(robot, q)
    model = build_model(kind, robot, q, points=tcp, readings=rig_readings(rig, tcp), rig=rig)
    mask = free_mask(model)
    assert all(mask[model.layout.index(f"tool.{c}")] for c in "xyz")
    # each model sees the tool: TCP positions, their displacements, or wire lengths to them
    ident = calibrate(model).identifiability
    assert ident.identifiable[model.layout.index("tool.x")]


def test_measured_base_frees_base_and_fixes_the_frame():
    robot = ur5()
    truth = _with(robot, j2_a=1e-3)
    q, pts = _tracker_data(robot, truth)
    model = build_model("position", robot, q, points=pts, base="measured")
    result = calibrate(model)
    v = result.values()
    assert all(v[f"rig.{c}"] == 0.0 for c in ("x", "y", "z", "rx", "ry", "rz"))
    base = [v[f"base.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")]
    expected = pose_from_transform(np.linalg.inv(transform_from_pose(TRACKER)))
    np.testing.assert_allclose(base, expected, atol=1e-9)  # [m, rad]
    assert v["j1.d"] == robot.joints[0].d
    # a measured base is the point of the option: its change is not checked
    assert result.plausibility().ok
    with pytest.raises(WirecalError, match="distances do not depend"):
        build_model("distance", robot, q, points=pts, base="measured")


def test_tcp_only_frees_tool_and_frame_and_keeps_the_joints():
    robot = ur5()
    truth = robot.replace(tool=(0.0, 0.0, 0.05))
    q, pts = _tracker_data(robot, truth)
    result = calibrate(PositionModel.build(robot, q, pts), tcp_only=True)
    assert set(result.identified_names) == {
        "tool.x", "tool.y", "tool.z", "rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz"
    }  # fmt: skip
    np.testing.assert_allclose(result.robot.tool, truth.tool, atol=1e-9)  # [m]
    assert result.robot.joints == robot.joints
    with pytest.raises(WirecalError, match="not both"):
        calibrate(PositionModel.build(robot, q, pts), tcp_only=True, free="j*.a")


def test_tolerances_expand_globs_by_kind_and_refuse_typos():
    names = ("j1.a", "j1.theta", "tool.z", "w1.scale")
    tol = expand_tolerances(
        names,
        {"length": 2, "angle": 0.5, "j1.*": 3},
        length_factor=1e-3,
        angle_factor=math.pi / 180,
    )
    assert tol["j1.a"] == pytest.approx(3e-3) and tol["j1.theta"] == pytest.approx(math.radians(3))
    assert tol["tool.z"] == pytest.approx(2e-3) and "w1.scale" not in tol
    with pytest.raises(WirecalError, match="matches no parameter"):
        expand_tolerances(names, {"j9.q": 1})
    for bad in (0, -1, float("nan"), "2", True):
        with pytest.raises(WirecalError, match="expected a number > 0"):
            expand_tolerances(names, {"j1.a": bad})


def test_a_400_mm_change_is_flagged_as_bad_data_and_a_tighter_tolerance_flags_more():
    robot = ur5()
    truth = _with(robot, j3_a=0.4, j2_d=1.5e-3)
    q, pts = _tracker_data(robot, truth, sigma=0.02e-3)
    model = PositionModel.build(robot, q, pts, sigma=0.02e-3)
    result = calibrate(model)
    plaus = plausibility(result)
    assert not plaus.ok and [f.name for f in plaus.flags] == ["j3.a"]
    flag = plaus.flags[0]
    assert flag.kind == "change" and flag.cause == "bad data" and flag.cause in CAUSES
    np.testing.assert_allclose(flag.change, 0.4, atol=1e-5)  # [m]
    assert flag.tolerance == pytest.approx(5e-3)
    # the robot file's tolerances, then the call's, tighten j2.d below its 1.5 mm change
    tight = calibrate(
        PositionModel.build(robot.replace(tolerances={"j2.d": 1e-3}), q, pts, sigma=0.02e-3)
    )
    assert {f.name for f in tight.plausibility().flags} == {"j3.a", "j2.d"}
    looser = plausibility(tight, {"j2.d": 2e-3, "j3.a": 0.5})
    assert looser.ok, looser.summary


def test_a_weakly_determined_parameter_is_flagged_by_its_std():
    robot = ur5()
    q, pts = _tracker_data(robot, robot, n=12, sigma=20e-3, seed=9)
    result = calibrate(PositionModel.build(robot, q, pts))
    std_flags = result.plausibility().std_flags
    assert std_flags and all(f.cause == "weakly determined" for f in std_flags)
    k = result.layout.index(std_flags[0].name)
    assert result.std[k] > result.tolerances[k]


def test_chi2_sentence_interprets_the_ratio():
    dof = 100
    high = chi2_test(ssr=dof * (5.6e-3) ** 2, sigma=1e-3, dof=dof)
    assert high["interpretation"].startswith("residuals 5.6× the stated noise: unmodelled")
    ok = chi2_test(ssr=dof * 1e-6, sigma=1e-3, dof=dof)
    assert "consistent with it" in ok["interpretation"] and ok["ratio"] == pytest.approx(1.0)
    low = chi2_test(ssr=dof * (0.3e-3) ** 2, sigma=1e-3, dof=dof)
    assert "too large" in low["interpretation"]


def test_before_is_the_nominal_robot_with_the_frame_fitted_like_after():
    robot = ur5()
    truth = _with(robot, j2_a=1e-3)
    q, pts = _tracker_data(robot, truth)
    result = calibrate(PositionModel.build(robot, q, pts))
    # nominal robot, frame fitted by an independent rigid fit of the measured points onto it
    from wirecal.geometry import fit_rigid_transform

    fit = fit_rigid_transform(pts, tcp_positions(robot, q))
    # fit.rms is over points (|r| per point), before.rms over the 3 coordinate rows
    np.testing.assert_allclose(result.before.rms, fit.rms / np.sqrt(3), rtol=1e-6)  # [m]
    assert "measurement frame fitted with each robot" in result.registration
    assert result.quantity == "position residual"


def test_poses_that_alone_excited_a_parameter_are_removed_then_it_is_fixed():
    # q5 is constant except at three corrupted poses: after they are flagged, nothing moves
    # joint 5, and what only its motion separated must not be solved from noise
    robot = ur5()
    rng = np.random.default_rng(12)
    q = random_poses(np.tile([-np.pi, np.pi], (6, 1)), 60, rng)
    q[:, 4] = 0.7
    q[[5, 20, 40], 4] = [-1.0, 1.9, 2.6]
    tcp = tcp_positions(_with(robot, j2_a=1e-3), q)
    tcp[[5, 20, 40]] += 0.05  # 50 mm off: gross errors
    full = calibrate(PositionModel.build(robot, q, tcp), fix="rig.*")
    robust = calibrate(PositionModel.build(robot, q, tcp), fix="rig.*", loss="soft_l1")
    assert robust.outlier_poses.tolist() == [5, 20, 40]
    lost = set(full.identified_names) - set(robust.identified_names)
    assert lost, "the re-analysis must fix what only the flagged poses excited"
    reasons = {f.name: f.reason for f in robust.identifiability.fixed}
    assert all("flagged as outliers" in reasons[n] for n in lost)
    assert np.all(np.isfinite(robust.std[robust.identifiability.identifiable]))
    assert robust.plausibility().ok, robust.plausibility().summary
    for name in lost:
        k = robust.layout.index(name)
        assert robust.x[k] == robust.model.x0[k]


@pytest.mark.parametrize(
    "call",
    [
        lambda m: calibrate("not a model"),
        lambda m: calibrate(m, method=3),
        lambda m: calibrate(m, outlier_k=float("nan")),
        lambda m: calibrate(m, tol="small"),
        lambda m: calibrate(m, max_nfev=2.5),
        lambda m: calibrate(m, f_scale=float("inf")),
        lambda m: calibrate(m, free=5),
        lambda m: calibrate(m, tcp_only="yes"),
        lambda m: calibrate(m, tolerances={"j1.a": float("nan")}),
        lambda m: free_mask(None),
        lambda m: analyse_identifiability(np.full((3, len(m.layout)), np.nan), m.layout,
                                          np.ones(len(m.layout), bool)),
        lambda m: analyse_identifiability(m.jacobian(m.x0), "layout", np.ones(3, bool)),
        lambda m: analyse_identifiability(m.jacobian(m.x0), m.layout, [1, 0]),
        lambda m: analyse_identifiability(m.jacobian(m.x0), m.layout, free_mask(m), rtol=-1),
        lambda m: build_model("position", "ur5", m.q, points=m.points),
        lambda m: build_model("position", m.robot, m.q, points=m.points, base="tracker"),
        lambda m: build_model("wire", m.robot, m.q, readings=m.points, rig="paper-3wire"),
        lambda m: PositionModel.build(m.robot, np.full_like(m.q, np.nan), m.points),
        lambda m: PositionModel.build(m.robot, m.q, np.full_like(m.points, np.inf)),
        lambda m: calibrate(m).predicted_tcp_error(np.full((2, 6), np.nan)),
        lambda m: calibrate(m).predicted_tcp_error("q"),
        lambda m: plausibility(object()),
        lambda m: PositionModel.build(m.robot, "q", m.points),
        lambda m: PositionModel.build(m.robot, m.q, "points"),
        lambda m: PositionModel.build(m.robot, m.q, m.points, sigma="0.1"),
        lambda m: PositionModel.build("ur5", m.q, m.points),
    ],
)  # fmt: skip
def test_bad_arguments_raise_wirecal_errors(call):
    robot = ur5()
    q, pts = _tracker_data(robot, robot, n=15)
    model = PositionModel.build(robot, q, pts)
    with pytest.raises(WirecalError):
        call(model)


def test_stated_units_of_a_result_flag_are_si():
    robot = ur5()
    truth = _with(robot, j2_theta=math.radians(2.0))
    q, pts = _tracker_data(robot, truth)
    flags = calibrate(PositionModel.build(robot, q, pts)).plausibility().flags
    flag = next(f for f in flags if f.name == "j2.theta")
    np.testing.assert_allclose(flag.change, math.radians(2.0), atol=1e-9)  # [rad]
    assert flag.tolerance == pytest.approx(math.radians(1.0))
    assert "2.000 deg (tolerance 1.000 deg)" in flag.text
    assert MM == 1e-3
