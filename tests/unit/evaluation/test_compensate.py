"""Compensation of targets: calibrated IK from the nominal solution, filtered targets, per-row
status. Known answers come from zero-offset errors whose correction is worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError, ModelError
from wirecal.evaluation import compensate, nominal_solution
from wirecal.geometry import rot_z
from wirecal.io import load_robot
from wirecal.kinematics import tcp_poses, tcp_positions
from wirecal.simulation import robot_with_errors

D2R = np.pi / 180
SE4300_TARGETS = np.array([[1.5, 0.3, 0.5], [2.0, -0.5, 1.0], [1.2, 1.1, -0.4]])  # m


def test_a_waist_zero_offset_is_undone_on_axis_1_alone():
    # True robot: θ1 = θ1,offset + δ + q1. Reaching the same point needs q1 − δ and the same
    # other axes; the kept flange yaw (ψ = θ1 + θ5) then needs q4 unchanged too. The filtered
    # target is the nominal FK at q1 − δ: the target turned by −δ about the base z axis.
    nominal = load_robot("se4300")
    delta = 0.2 * D2R  # at most 2.06 m × 0.2° = 7.2 mm: within the 10 mm correction limit
    calibrated = robot_with_errors(nominal, {"j1.theta": delta})
    comp = compensate(nominal, calibrated, SE4300_TARGETS)
    assert comp.status.tolist() == ["ok"] * 3
    assert comp.orientation == "yaw" and not comp.orientation_given
    expected_q = comp.q_start - np.array([delta, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(comp.q, expected_q, atol=1e-9)  # rad
    np.testing.assert_allclose(
        comp.filtered_positions, SE4300_TARGETS @ rot_z(-delta).T, atol=1e-9
    )  # m
    np.testing.assert_allclose(comp.position_error, 0.0, atol=1e-9)  # m


def test_the_nominal_start_is_the_closed_form_solution_of_the_se4300():
    # By hand for the nominal SE4300 (tool at the flange centre, θ1,offset = 0): the waist
    # angle of a target is atan2(y, x).
    nominal = load_robot("se4300")
    q = nominal_solution(nominal, SE4300_TARGETS)
    np.testing.assert_allclose(
        q[:, 0], np.arctan2(SE4300_TARGETS[:, 1], SE4300_TARGETS[:, 0]), atol=1e-12
    )  # rad
    np.testing.assert_allclose(tcp_positions(nominal, q), SE4300_TARGETS, atol=1e-9)  # m


def test_compensating_with_the_nominal_model_changes_nothing():
    nominal = load_robot("se4300")
    comp = compensate(nominal, nominal, SE4300_TARGETS, yaw=[0.1, -0.2, 0.3])
    assert comp.orientation == "yaw" and comp.orientation_given
    np.testing.assert_allclose(comp.q, comp.q_start, atol=1e-9)  # rad
    np.testing.assert_allclose(comp.shift, 0.0, atol=1e-9)  # m
    np.testing.assert_allclose(comp.filtered_yaw, [0.1, -0.2, 0.3], atol=1e-9)  # rad


def test_a_given_flange_yaw_is_reached_by_the_calibrated_model():
    nominal = load_robot("se4300")
    calibrated = robot_with_errors(nominal, {"j1.theta": 0.2 * D2R, "j5.theta": -0.4 * D2R})
    yaw = np.array([0.5, 1.0, -0.7])
    comp = compensate(nominal, calibrated, SE4300_TARGETS, yaw=yaw)
    poses = tcp_poses(calibrated, comp.q)
    np.testing.assert_allclose(np.arctan2(poses[:, 1, 0], poses[:, 0, 0]), yaw, atol=1e-9)  # rad
    np.testing.assert_allclose(poses[:, :3, 3], SE4300_TARGETS, atol=1e-9)  # m
    # By hand: the position needs q1 = q1,nom − 0.2°; ψ = θ1 + θ5 = (q1 + 0.2°) + (q4 − 0.4°)
    # (offsets 0) equals the nominal ψ only with q4 = q4,nom + 0.4°.
    np.testing.assert_allclose(comp.q[:, 0] - comp.q_start[:, 0], -0.2 * D2R, atol=1e-9)  # rad
    np.testing.assert_allclose(comp.q[:, 3] - comp.q_start[:, 3], 0.4 * D2R, atol=1e-9)  # rad


def test_a_six_axis_arm_keeps_the_taught_configuration_and_orientation():
    # UR5 with a zero offset δ on axis 6 (tool on the axis 6 line): position unchanged, the
    # orientation kept from the nominal solution at the taught axes ⇒ q6 − δ, others equal.
    nominal = load_robot("ur5")
    delta = 0.5 * D2R
    calibrated = robot_with_errors(nominal, {"j6.theta": delta})
    q_taught = np.array([[0.3, -1.2, 1.4, -1.0, -1.5, 0.2], [-0.8, -0.7, -1.5, 0.4, 1.2, -0.6]])
    targets = tcp_positions(nominal, q_taught)
    comp = compensate(nominal, calibrated, targets, q0=q_taught)
    assert comp.orientation == "rotation" and not comp.orientation_given
    np.testing.assert_allclose(comp.q_start, q_taught, atol=1e-8)  # rad
    np.testing.assert_allclose(comp.q, q_taught - [0, 0, 0, 0, 0, delta], atol=1e-8)  # rad
    # filtered orientation = nominal FK at the corrected axes = R_taught · Rz(−δ)
    r_taught = tcp_poses(nominal, q_taught)[:, :3, :3]
    np.testing.assert_allclose(comp.filtered_rotations, r_taught @ rot_z(-delta), atol=1e-8)


def test_unreachable_and_limit_violating_targets_are_reported_per_row():
    nominal = load_robot("se4300")
    # q1 = atan2(y, x) = 170° is outside the waist limits ±160°; (9, 0, 0) m is beyond reach.
    at_170 = 1.8 * np.array([np.cos(170 * D2R), np.sin(170 * D2R), 0.0]) + [0, 0, 0.3]
    targets = np.vstack([SE4300_TARGETS[0], at_170, [9.0, 0.0, 0.0]])
    comp = compensate(nominal, robot_with_errors(nominal, {"j2.a": 1e-3}), targets)
    assert comp.status.tolist() == ["ok", "joint_limits", "unreachable"]
    assert comp.ok.tolist() == [True, False, False]
    assert comp.position_error[2] > 5.0  # m: the distance still to go


def test_bad_targets_and_mismatched_models_are_rejected():
    se, ur = load_robot("se4300"), load_robot("ur5")
    with pytest.raises(ModelError, match="compensation needs the calibrated model of the same"):
        compensate(se, ur, SE4300_TARGETS)
    with pytest.raises(DataError, match=r"targets: expected shape \(n_targets, 3\)"):
        compensate(se, se, np.zeros((2, 2)))
    with pytest.raises(DataError, match=r"targets: row 1 is not finite"):
        compensate(se, se, [[1.5, 0, 0.5], [np.nan, 0, 0]])
    with pytest.raises(DataError, match="has 4 axes: a full orientation target needs at least 6"):
        compensate(se, se, SE4300_TARGETS, rotations=np.tile(np.eye(3), (3, 1, 1)))
    with pytest.raises(DataError, match="give either rotations or yaw, not both"):
        compensate(ur, ur, SE4300_TARGETS, rotations=np.tile(np.eye(3), (3, 1, 1)), yaw=0.0)
    with pytest.raises(DataError, match=r"rotations\[0\] is not a rotation matrix"):
        compensate(ur, ur, SE4300_TARGETS, rotations=np.tile(2 * np.eye(3), (3, 1, 1)))
    with pytest.raises(DataError, match=r"rotations: expected shape \(3, 3, 3\)"):
        compensate(ur, ur, SE4300_TARGETS, rotations=np.eye(3))
    with pytest.raises(DataError, match=r"yaw: entry 2 is not finite"):
        compensate(se, se, SE4300_TARGETS, yaw=[0.0, 0.0, np.inf])
    with pytest.raises(DataError, match="q0: expected 1 or 3 rows"):
        compensate(se, se, SE4300_TARGETS, q0=np.zeros((2, 4)))


# --- correction limits (issue 12.3) ------------------------------------------------------

UR5_Q = np.array([[0.3, -1.2, 1.4, -1.0, -1.5, 0.2], [-0.8, -0.7, -1.5, 0.4, 1.2, -0.6]])


def _ur5_with(change: dict[str, float]):
    nominal = load_robot("ur5")
    return nominal, robot_with_errors(nominal, change)


def test_a_400_mm_base_height_change_is_refused_as_correction_too_large():
    # j1.d + 0.4 m lifts every TCP by 0.4 m along base z (d1 translates the whole chain):
    # by hand the calibrated solution is the nominal one of the target 0.4 m lower, so
    # the filtered target is target − (0, 0, 0.4) and the correction is 400 mm.
    nominal, calibrated = _ur5_with({"j1.d": 0.4})
    targets = tcp_positions(nominal, UR5_Q)
    comp = compensate(nominal, calibrated, targets, q0=UR5_Q)
    assert comp.status.tolist() == ["correction_too_large"] * 2
    assert comp.ik_status.tolist() == ["ok", "ok"] and not comp.ok.any() and comp.refused.all()
    np.testing.assert_allclose(comp.correction, 0.4, atol=1e-9)  # m
    with pytest.raises(DataError) as err:
        comp.check(source="t.csv", lines=[3, 4], labels=["A", "B"], robot=calibrated)
    msg = str(err.value)
    assert msg.startswith("t.csv: line 3 (target A): correction 400 mm exceeds the limit of 10 mm")
    assert "2 of 2 targets refused (lines 3, 4)" in msg and "\n" not in msg
    # allowed deliberately: the same solve, status ok, shift by hand
    free = compensate(nominal, calibrated, targets, q0=UR5_Q, max_correction=np.inf)
    assert free.status.tolist() == ["ok", "ok"]
    np.testing.assert_allclose(free.shift, np.tile([0.0, 0.0, -0.4], (2, 1)), atol=1e-9)  # m
    free.check()  # nothing refused: no error


@pytest.mark.parametrize(("limit_mm", "status"), [(4.0, "correction_too_large"), (6.0, "ok")])
def test_the_position_limit_is_compared_with_the_hand_computed_correction(limit_mm, status):
    nominal, calibrated = _ur5_with({"j1.d": 0.005})  # 5 mm along base z, by hand
    comp = compensate(
        nominal, calibrated, tcp_positions(nominal, UR5_Q), q0=UR5_Q, max_correction=limit_mm / 1e3
    )
    np.testing.assert_allclose(comp.correction, 0.005, atol=1e-9)  # m
    assert comp.status.tolist() == [status] * 2


def test_an_orientation_correction_over_the_angle_limit_is_refused():
    # UR5 with θ6 offset 2°: the TCP lies on the axis-6 line, so the position correction is
    # 0 and the kept orientation needs q6 − 2°: a 2° orientation correction, by hand.
    nominal, calibrated = _ur5_with({"j6.theta": 2 * D2R})
    targets = tcp_positions(nominal, UR5_Q)
    comp = compensate(nominal, calibrated, targets, q0=UR5_Q)
    np.testing.assert_allclose(comp.correction, 0.0, atol=1e-9)  # m
    np.testing.assert_allclose(comp.angle_correction, 2 * D2R, atol=1e-9)  # rad
    assert comp.status.tolist() == ["correction_too_large"] * 2
    assert "orientation correction 2 deg exceeds the limit of 1 deg" in comp.refusal_message()
    wide = compensate(nominal, calibrated, targets, q0=UR5_Q, max_angle_correction=3 * D2R)
    assert wide.status.tolist() == ["ok", "ok"]


def test_a_flange_yaw_correction_is_measured_about_the_base_z_axis():
    # SE4300 with θ5 offset −1.5°: position unchanged (tool at the flange centre), the
    # kept yaw ψ = θ1 + θ5 needs q4 + 1.5°, so the filtered yaw is the target's + 1.5°.
    nominal = load_robot("se4300")
    calibrated = robot_with_errors(nominal, {"j5.theta": -1.5 * D2R})
    comp = compensate(nominal, calibrated, SE4300_TARGETS, yaw=[0.5, 1.0, -0.7])
    np.testing.assert_allclose(comp.angle_correction, 1.5 * D2R, atol=1e-9)  # rad
    assert comp.status.tolist() == ["correction_too_large"] * 3
    ok = compensate(
        nominal, calibrated, SE4300_TARGETS, yaw=[0.5, 1.0, -0.7], max_angle_correction=2 * D2R
    )
    assert ok.ok.all()


def test_axis_limits_refuse_unless_allowed_and_the_message_names_axis_and_limits():
    nominal = load_robot("se4300")
    at_170 = 1.8 * np.array([np.cos(170 * D2R), np.sin(170 * D2R), 0.0]) + [0, 0, 0.3]
    targets = np.vstack([SE4300_TARGETS[0], at_170])
    comp = compensate(nominal, nominal, targets)
    assert comp.status.tolist() == ["ok", "joint_limits"] and comp.refused.tolist() == [0, 1]
    msg = comp.refusal_message(lines=[7, 8], robot=nominal)
    assert msg.startswith("line 8 (target x, y, z = ")
    assert "corrected axis q1 = 170 deg is outside its limits [-160, 160] deg" in msg
    allowed = compensate(nominal, nominal, targets, allow_out_of_limits=True)
    assert allowed.status.tolist() == ["ok", "ok"]
    assert allowed.within_limits.tolist() == [True, False]
    np.testing.assert_allclose(np.degrees(allowed.q[1, 0]), 170.0, atol=1e-9)  # deg


def test_a_failing_plausibility_block_of_the_calibrated_robot_is_carried_and_named():
    nominal, calibrated = _ur5_with({"j1.d": 0.4})
    block = {"ok": False, "flags": [{"name": "j1.d"}], "summary": "j1.d moved 400 mm."}
    flagged = calibrated.replace(metadata={"identification": {"plausibility": block}})
    targets = tcp_positions(nominal, UR5_Q)
    comp = compensate(nominal, flagged, targets, q0=UR5_Q)
    assert comp.plausibility == block and comp.plausibility_failed
    assert comp.refusal_message().endswith(
        "the calibrated robot failed its plausibility check: j1.d moved 400 mm."
    )
    good = calibrated.replace(metadata={"identification": {"plausibility": {"ok": True}}})
    assert not compensate(nominal, good, targets, q0=UR5_Q).plausibility_failed
    assert compensate(nominal, calibrated, targets, q0=UR5_Q).plausibility is None


# --- argument checks (issue 13.10) --------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"nominal": "se4300"}, "nominal: expected a RobotModel, got the string 'se4300'"),
        ({"calibrated": None}, "calibrated: expected a RobotModel, got None"),
        ({"positions": "1.5, 0, 0.5"}, "targets: expected numbers, got the string"),
        ({"positions": [[1.5, 0, 0.5], [1.5, 0]]}, "targets: expected numbers, got a list of un"),
        ({"positions": [["a", "b", "c"]]}, "targets: expected numbers, got text"),
        ({"positions": [[1.5, None, 0.5]]}, "targets: expected numbers, got values of type"),
        ({"positions": np.zeros((0, 3))}, r"targets: expected shape \(n_targets, 3\)"),
        ({"positions": [[1.5, 0, np.inf]]}, r"targets: row 0 is not finite"),
        ({"yaw": [0.0, np.nan, 0.0]}, r"yaw: entry 1 is not finite"),
        ({"yaw": [0.0, 0.0]}, r"yaw: expected one value or shape \(3,\)"),
        ({"q0": np.full(4, np.nan)}, r"q0: entry 0 is not finite"),
        ({"q0": np.zeros(3)}, "q0: robot 'se4300' has 4 axes"),
        ({"max_correction": 0.0}, r"max_correction: expected a number > 0 \[m\], got 0"),
        ({"max_correction": np.nan}, r"max_correction: expected a finite number \[m\], got nan"),
        ({"max_correction": "10"}, "max_correction: expected a number .*, got the string '10'"),
        ({"max_angle_correction": -1.0}, r"max_angle_correction: expected a number > 0 \[rad\]"),
        ({"allow_out_of_limits": "yes"}, "allow_out_of_limits: expected True or False"),
        ({"tol": 0.0}, "tol: expected a number > 0, got 0"),
        ({"max_iter": 2.5}, "max_iter: expected a whole number, got 2.5"),
    ],
)
def test_bad_arguments_raise_a_data_error_naming_the_argument(kwargs, message):
    se = load_robot("se4300")
    args = {"nominal": se, "calibrated": se, "positions": SE4300_TARGETS, **kwargs}
    with pytest.raises(DataError, match=message):
        compensate(args.pop("nominal"), args.pop("calibrated"), args.pop("positions"), **args)


def test_nominal_solution_checks_its_arguments_too():
    se = load_robot("se4300")
    with pytest.raises(DataError, match="nominal: expected a RobotModel"):
        nominal_solution(object(), SE4300_TARGETS)
    with pytest.raises(DataError, match=r"targets: row 1 is not finite"):
        nominal_solution(se, [[1.5, 0, 0.5], [np.nan, 0, 0]])
    with pytest.raises(DataError, match="rotations: expected numbers, got text"):
        nominal_solution(load_robot("ur5"), SE4300_TARGETS, rotations=[["x"] * 3] * 3)
