"""Joint error terms in identification (issue 11 item 3): a known simulated gear/encoder
scale error recovered through ``calibrate`` noise-free, free by default, with its own unit
in the column scaling and plausibility, and reported when it trades with a geometric
parameter.

Truths are built by hand (SI): a generic 6R arm (``ident_cases.generic_6r``) with 1 mm /
1 mrad DH errors (all but j6.theta) and scale errors of a few 1e-4, measured as exact TCP
points in a known tracker frame.
"""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import generic_6r, perturbed, random_poses, se4300, to_frame

from wirecal.identification import (
    PositionModel,
    analyse_identifiability,
    calibrate,
    default_tolerance,
    free_mask,
    parameter_units,
)
from wirecal.identification._plausibility import edge_value
from wirecal.kinematics import robot_layout, tcp_positions

PARAM_ATOL = 1e-9  # [m, rad or 1]
SCALES = {"j2": 4e-4, "j3": -7e-4, "j5": 2.5e-4}
FRAME = np.array([1.2, -0.4, 0.3, 0.05, -0.08, 2.1])  # rig2base [m, rad]


def _truth_and_nominal():
    nominal = generic_6r().with_terms({j: ["scale"] for j in SCALES})
    rng = np.random.default_rng(21)
    # j6.theta is left exact: it trades with tool.y only to first order (a6·sin δθ), which
    # the linear combinations of the check below describe only to ~1e-9 m
    patterns = ("j*.a", "j*.d", "j*.alpha", "j[1-5].theta")
    geometric = perturbed(nominal, patterns, rng)
    truth = geometric.with_terms({j: {"scale": {"scale": s}} for j, s in SCALES.items()})
    return nominal, truth


def test_a_known_scale_error_is_recovered_noise_free() -> None:
    nominal, truth = _truth_and_nominal()
    q = random_poses(nominal.limits, 60, np.random.default_rng(4))
    points = to_frame(tcp_positions(truth, q), FRAME)
    model = PositionModel.build(nominal, q, points, rig2base=FRAME)
    layout = model.layout
    free = free_mask(model, fix="rig.*")  # the frame is known
    assert all(free[layout.index(f"{j}.scale")] for j in SCALES)  # free by default
    result = calibrate(model, fix="rig.*")
    assert result.success
    ident = result.identifiability
    for j, s in SCALES.items():
        k = layout.index(f"{j}.scale")
        assert ident.identifiable[k]
        assert abs(result.x[k] - s) <= PARAM_ATOL
    # every identified parameter, once the fixed ones' combinations are accounted for
    x_true = np.concatenate([truth.parameter_vector(), FRAME])
    expected = x_true.copy()
    for fixed in ident.fixed:
        k = layout.index(fixed.name)
        for other, c in fixed.combination.items():
            expected[layout.index(other)] += c * (x_true[k] - model.x0[k])
    got = result.x[ident.identifiable]
    np.testing.assert_allclose(got, expected[ident.identifiable], atol=PARAM_ATOL, rtol=0)
    # the calibrated robot carries the identified scales (what a robot file will write)
    calibrated = model.robot_at(result.x)
    assert dict(calibrated.terms)["j3.scale"] == pytest.approx(SCALES["j3"], abs=PARAM_ATOL)
    q_val = random_poses(nominal.limits, 30, np.random.default_rng(5))
    err = tcp_positions(calibrated, q_val) - tcp_positions(truth, q_val)
    assert np.max(np.abs(err)) < 1e-9  # [m]


def test_the_se4300_passive_joint_scale_is_recovered() -> None:
    """A scale on the SE4300's j2 (it drives j4 through the coupling too, but the scale is
    of j2's own variable) from exact points, with the frame known."""
    nominal = se4300().with_terms({"j2": ["scale"]})
    truth = nominal.with_terms({"j2": {"scale": {"scale": 6e-4}}})
    q = random_poses(nominal.limits, 40, np.random.default_rng(9))
    model = PositionModel.build(nominal, q, to_frame(tcp_positions(truth, q), FRAME), FRAME)
    result = calibrate(model, fix="rig.*")
    k = model.layout.index("j2.scale")
    assert result.identifiability.identifiable[k]
    assert abs(result.x[k] - 6e-4) <= PARAM_ATOL


def test_a_scale_that_trades_with_the_joint_offset_is_reported() -> None:
    """Poses with q2 held at 0.7 rad: j2.scale moves the TCP exactly like 0.7·j2.theta, so it
    is not identifiable on its own and the report names the combination."""
    nominal = generic_6r().with_terms({"j2": ["scale"]})
    rng = np.random.default_rng(6)
    q = random_poses(nominal.limits, 40, rng)
    q[:, 1] = 0.7
    model = PositionModel.build(nominal, q, to_frame(tcp_positions(nominal, q), FRAME), FRAME)
    result = calibrate(model, fix="rig.*")
    ident = result.identifiability
    k = model.layout.index("j2.scale")
    assert not ident.identifiable[k] and ident.identifiable[model.layout.index("j2.theta")]
    fixed = next(f for f in ident.fixed if f.name == "j2.scale")
    assert fixed.combination["j2.theta"] == pytest.approx(0.7, rel=1e-6)
    assert "j2.scale is not identifiable on its own" in fixed.describe()
    assert "j2.theta + 0.7·j2.scale" in fixed.describe()


def test_the_scale_has_its_own_unit_in_scaling_tolerance_and_edges() -> None:
    nominal = generic_6r().with_terms({"j2": ["scale"]})
    layout = robot_layout(nominal)
    assert layout.units()[-1] == "1" and not layout.is_angle()[-1]
    assert parameter_units(layout)[-1] == 1e-3  # 1e-3 of a scale weighs as 1 mm, 1 mrad
    assert default_tolerance("j2.scale") == 1e-3
    assert edge_value("j2.scale", 2e-4) == (2e-4, "1")  # not 0.2 "mm"
    assert edge_value("j2.a", 2e-4) == (pytest.approx(0.2), "mm")
    # the scaling is what makes the analysis unit-free: rescaling the column does not
    # change the rank decision
    q = random_poses(nominal.limits, 30, np.random.default_rng(1))
    model = PositionModel.build(nominal, q, to_frame(tcp_positions(nominal, q), FRAME), FRAME)
    free = free_mask(model, fix="rig.*")
    ident = analyse_identifiability(model.jacobian(model.x0), model.layout, free)
    assert ident.identifiable[model.layout.index("j2.scale")]


def _every_model_with_terms():
    """Every residual model kind on a UR5 carrying a scale on each joint, with its truth's
    exact measurements (the term columns reach every model through the robot's layout)."""
    from ident_cases import ur5, ur5_rigs

    from wirecal.identification import DistanceModel, WireModel, point_distance_model
    from wirecal.measurement import rig_readings

    nominal = ur5().with_terms({f"j{i}": ["scale"] for i in range(1, 7)})
    truth = nominal.with_terms({f"j{i}": {"scale": {"scale": 1e-4 * i}} for i in range(1, 7)})
    rng = np.random.default_rng(31)
    q = random_poses(np.tile([-np.pi, np.pi], (6, 1)), 25, rng)
    tcp = tcp_positions(truth, q)
    rigs = ur5_rigs()
    return {
        "position": PositionModel.build(nominal, q, to_frame(tcp, FRAME), FRAME),
        "distance": DistanceModel.build(nominal, q, to_frame(tcp, FRAME)),
        "distance-all": DistanceModel.build(nominal, q, tcp, pairs="all"),
        "wire": WireModel.build(
            nominal, q, rig_readings(rigs["paper-3wire"], tcp), rigs["paper-3wire"]
        ),
        "point-distance": point_distance_model(
            nominal, q, rig_readings(rigs["paper-1d"], tcp), rigs["paper-1d"]
        ),
    }


MODELS_WITH_TERMS = _every_model_with_terms()


@pytest.mark.parametrize("kind", list(MODELS_WITH_TERMS))
def test_every_model_differentiates_and_frees_the_terms(kind: str) -> None:
    model = MODELS_WITH_TERMS[kind]
    names = [f"j{i}.scale" for i in range(1, 7)]
    free = free_mask(model)
    assert all(free[model.layout.index(n)] for n in names)
    rng = np.random.default_rng(2)
    x = model.x0.copy()
    x[[model.layout.index(n) for n in names]] += rng.normal(0, 1e-3, 6)
    h = 1e-6
    cols = [model.layout.index(n) for n in names]
    analytic = model.jacobian(x)[:, cols]
    for j, k in enumerate(cols):
        e = np.zeros_like(x)
        e[k] = h
        numeric = (model.residuals(x + e) - model.residuals(x - e)) / (2 * h)
        # truncation ~h²·|r'''| and round-off ~eps·|r|/h for |r| ≈ 1 m [m per unit scale]
        np.testing.assert_allclose(analytic[:, j], numeric, rtol=0, atol=1e-8)
