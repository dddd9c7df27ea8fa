"""Noise-free known truth: every model, on the SE4300 (the paper's Table 2 error model) and on
6-axis arms, recovers what the data determine.

A base-set parameter B estimates ``x_B + Σ_k c_k (x_k − x_k,nominal)`` over the fixed
parameters k it absorbs; the expected values are built from the truth and the reported
coefficients, and, for the SE4300, also computed by hand from the paper's tables.
"""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import (
    MM,
    MODEL_CASES,
    Measured,
    ModelCase,
    RobotCase,
    from_frame,
    kabsch,
    random_poses,
    robot_cases,
    to_frame,
)

from wirecal.geometry import pose_from_transform, transform_from_pose
from wirecal.identification import CalibrationResult, calibrate
from wirecal.kinematics import tcp_positions

ROBOTS = robot_cases()
N_POSES = 50
N_VALIDATION = 200
PARAM_ATOL = 1e-9  # [m or rad]
TCP_ATOL = 1e-9  # [m] (= 1e-6 mm)


def true_vector(case: RobotCase, measured: Measured) -> np.ndarray:
    """The truth in the model's layout: robot quantities, then the frame (if any).

    With the frame free, the frame absorbs the robot's errors of d1 and θ1 (they trade with
    rig.z and rig.rz; the frame's side is identified): ``Rz(θ+δθ) Tz(d+δd) = Rz(δθ) Tz(δd)
    Rz(θ) Tz(d)``, so the robot with nominal d1, θ1 sees the points through the frame
    ``Tz(−δd) Rz(−δθ) rig2base`` — exactly, not only to first order.
    """
    x = case.truth.parameter_vector()
    if measured.rig2base_true is None:
        return x
    frame = np.asarray(measured.rig2base_true, dtype=float)
    if "rig.*" in measured.free:
        layout, x_nom = measured.model.layout, measured.model.x0
        i_d, i_t = layout.index("j1.d"), layout.index("j1.theta")
        dd, dt = x[i_d] - x_nom[i_d], x[i_t] - x_nom[i_t]
        x[i_d], x[i_t] = x_nom[i_d], x_nom[i_t]
        shift = transform_from_pose([0.0, 0.0, -dd, 0.0, 0.0, 0.0])
        turn = transform_from_pose([0.0, 0.0, 0.0, 0.0, 0.0, -dt])
        frame = pose_from_transform(shift @ turn @ transform_from_pose(frame))
    return np.concatenate([x, frame])


def expected_from_combinations(result: CalibrationResult, x_true: np.ndarray) -> np.ndarray:
    layout = result.layout
    x_nom = result.model.x0
    expected = x_true.copy()
    for fixed in result.identifiability.fixed:
        k = layout.index(fixed.name)
        for base_name, c in fixed.combination.items():
            expected[layout.index(base_name)] += c * (x_true[k] - x_nom[k])
    return expected


def cases(known_bugs: dict[tuple[str, str], pytest.MarkDecorator] | None = None):
    """Every (model case, robot case), with the marks of known bugs."""
    known_bugs = known_bugs or {}
    return [
        pytest.param(
            m,
            r,
            id=f"{m.name}-{r.name}",
            marks=[known_bugs[(m.name, r.name)]] if (m.name, r.name) in known_bugs else [],
        )
        for m in MODEL_CASES
        for r in ROBOTS
    ]


def fit(case: RobotCase, model_case: ModelCase, seed: int = 3):
    rng = np.random.default_rng(seed)
    q = random_poses(case.q_limits, N_POSES, rng)
    measured = model_case.build(case, q, rng)
    result = calibrate(measured.model, free=measured.free, fix=measured.fix)
    return measured, result, rng


@pytest.mark.parametrize(("model_case", "robot_case"), cases())
def test_noise_free_fit_converges_to_zero_residual(robot_case, model_case):
    _, result, _ = fit(robot_case, model_case)
    assert result.success, result.message
    assert result.after.rms < 1e-9  # [m]
    assert result.after.max_abs < 1e-9  # [m]


@pytest.mark.parametrize(("model_case", "robot_case"), cases())
def test_identifiable_parameters_recover_truth_through_their_combinations(robot_case, model_case):
    measured, result, _ = fit(robot_case, model_case)
    expected = expected_from_combinations(result, true_vector(robot_case, measured))
    ident = result.identifiability.identifiable
    names = result.layout.names_where(ident)
    np.testing.assert_allclose(
        result.x[ident], expected[ident], rtol=0, atol=PARAM_ATOL, err_msg=str(names)
    )  # [m, rad]
    # parameters outside the base set stay at their nominal (start) values
    np.testing.assert_array_equal(result.x[~ident], result.model.x0[~ident])


@pytest.mark.parametrize(("model_case", "robot_case"), cases())
def test_identified_tcp_equals_truth_on_new_poses(robot_case, model_case):
    measured, result, rng = fit(robot_case, model_case)
    q_val = random_poses(robot_case.q_limits, N_VALIDATION, rng)
    identified = tcp_positions(result.robot, q_val)
    truth = tcp_positions(robot_case.truth, q_val)
    if not measured.sees_frame:
        # the model cannot see where the cloud is: compare after the best rigid motion
        r, t = kabsch(truth, identified)
        truth = truth @ r.T + t
        assert abs(np.linalg.det(r) - 1.0) < 1e-12
    elif measured.rig2base_true is not None:
        # free frame: j1.d / j1.theta trade with rig.z / rig.rz, so the identified base
        # frame is wherever the identified rig2base puts the tracker's points
        rig_id = result.x[result.model.n_robot :]
        truth = from_frame(to_frame(truth, measured.rig2base_true), rig_id)
    np.testing.assert_allclose(identified, truth, rtol=0, atol=TCP_ATOL)  # [m]


# -- the SE4300, by hand from the paper's tables -------------------------------------------------
#
# Table 2 (truth) vs Table 3 (nominal): a = [392, 1218, 1303, 220, 0] vs [390, 1220, 1300,
# 225, 0], d5 = −158 vs −160, every alpha and theta equal. With the passive joint keeping
# link 4 parallel to x1 (θ2 + θ3 + θ4 = −90 + 138 − 48 = 0) and z4 = +z0 (α1 = −90°, α4 =
# +90°): a4 acts exactly like a1 and d5 exactly like d1, so with j4.a and j5.d fixed at
# nominal the fit must give
#     j1.a = 392 + (220 − 225) = 387 mm,    j1.d = 0 + (−158 − (−160)) = +2 mm,
# and a distance model, blind to a translation along z0, leaves j1.d at 0.
SE4300 = ROBOTS[0]
SE4300_BY_HAND_MM = {"j1.a": 387.0, "j2.a": 1218.0, "j3.a": 1303.0, "j5.a": 0.0, "j2.d": 0.0}


def _se4300_values(model_case_name: str) -> dict[str, float]:
    case = next(c for c in MODEL_CASES if c.name == model_case_name)
    _, result, _ = fit(SE4300, case)
    return result.values()


def test_se4300_position_with_known_frame_gives_table2_values_by_hand():
    values = _se4300_values("position-frame-known")
    for name, value_mm in {**SE4300_BY_HAND_MM, "j1.d": 2.0}.items():
        np.testing.assert_allclose(values[name], value_mm * MM, atol=1e-9, err_msg=name)  # [m]
    np.testing.assert_allclose(values["j4.a"], 225.0 * MM, atol=0)  # fixed at nominal [m]
    np.testing.assert_allclose(values["j5.d"], -160.0 * MM, atol=0)  # [m]


def test_se4300_position_with_free_frame_keeps_j1_d_and_puts_the_height_in_the_frame():
    # the frame starts 3 mm too high (ident_cases._position); rig.z is identified in place of
    # j1.d (the frame wins the tie), so j1.d stays nominal and the frame carries the +2 mm
    # of d5 (z4 = +z0): the nominal robot's TCP sits 2 mm lower than the true one, so the
    # frame maps the points 2 mm lower: rig.z = true height − 2 mm, the 3 mm start offset gone
    case = next(c for c in MODEL_CASES if c.name == "position-frame-free")
    measured, result, _ = fit(SE4300, case)
    values = result.values()
    for name, value_mm in {**SE4300_BY_HAND_MM, "j1.d": 0.0}.items():
        np.testing.assert_allclose(values[name], value_mm * MM, atol=1e-9, err_msg=name)  # [m]
    np.testing.assert_allclose(
        values["rig.z"], measured.rig2base_true[2] - 2.0 * MM, atol=1e-9
    )  # [m]


@pytest.mark.parametrize("name", ["distance", "distance-all"])
def test_se4300_distance_models_give_table2_values_by_hand(name):
    values = _se4300_values(name)
    for pname, value_mm in {**SE4300_BY_HAND_MM, "j1.d": 0.0}.items():
        np.testing.assert_allclose(values[pname], value_mm * MM, atol=1e-9, err_msg=pname)  # [m]


# -- convergence to round-off ---------------------------------------------------------------------


def _generic_6r_exact_fit(method: str):
    case = ROBOTS[2]  # generic-6r
    model_case = next(c for c in MODEL_CASES if c.name == "position-frame-free")
    rng = np.random.default_rng(3)
    q = random_poses(case.q_limits, N_POSES, rng)
    measured = model_case.build(case, q, rng)
    result = calibrate(measured.model, free=measured.free, method=method)
    expected = expected_from_combinations(result, true_vector(case, measured))
    ident = result.identifiability.identifiable
    return result.x[ident], expected[ident]


def test_lm_reaches_the_truth_to_round_off_on_noise_free_data():
    x, expected = _generic_6r_exact_fit("lm")
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-12)  # [m, rad]


def test_trf_reaches_the_truth_to_round_off_on_noise_free_data():
    # Minimal reproduction of the early stop: lm reaches 2e-15 here, trf leaves 5e-11.
    x, expected = _generic_6r_exact_fit("trf")
    np.testing.assert_allclose(x, expected, rtol=0, atol=1e-12)  # [m, rad]
