"""How many parameters the data determine, which ones, and the combinations of the rest —
each expected set and coefficient derived by hand from the robot's geometry.

Derivations (standard DH, TCP = origin of the last frame, tool fixed):

SE4300 (20 DH parameters, 5 joints; j4 passive with θ4 = −48° − q2 − q3, so x4 ∥ x1 and
z4 = +z0 in every pose; z1 ∥ z2 ∥ z3 horizontal; a5 = 0, tool 0):
  * d3, d4 move the TCP along z1 like d2                        → j2.d + j3.d, j2.d + j4.d
  * a4 along x4 = x1 like a1; d5 along z4 = z0 like d1           → j1.a + j4.a, j1.d + j5.d
  * α4: x4 × (d5 z4) = 0.16 z1 m/rad                             → j2.d + 0.16·j4.alpha
  * θ4: z1 × (a4 x4 + d5 z4) = −0.225 z0 − 0.16 x1 m/rad         → j1.d, j1.a partners
  * α5, θ5 do not move a TCP on axis 5 (a5 = 0)                 → no effect
  position, frame known: 20 − 8 = 12; frame free: + 6 − 2 (rig.z ≡ j1.d, rig.rz ≡ j1.theta)
  = 16; distances (blind to a rigid motion, here j1.d and j1.theta): 12 − 2 = 10, also
  with all pairs.

A 6R arm: the classical count of independent parameters for position measurements with
base and tool free is 4R + 2P + 3 = 27 (Everett/Hollerbach/Roth; full pose gives 4R + 2P
+ 6). Our set is 24 DH + 6 frame with the tool fixed at the frame-6 origin: rig.z ≡ j1.d and
rig.rz ≡ j1.theta leave 28, α6 does not move the frame-6 origin: 27 — the classical count,
reached by the generic arm of ``ident_cases``. Known frame: 24 − 1 = 23; distances: 24 − 1 −
2 = 21. The UR5 loses more, from its nominal geometry:
  * a6 = 0: θ6 turns a TCP on axis 6                              → no effect (−1)
  * a5 = 0 and the TCP on axis 6 (d6 = 82.3 mm along z5 ⊥ z4): α5 moves it by d6·z4, like
    d5; θ5 by −d6·x5, like a5                                     → −2
  * z1 ∥ z2 ∥ z3 (joints 2–4): d3 and d4 act like d2 (plain DH)   → −2
  position, frame free: 27 − 1 − 2 − 2 = 22; known frame: 24 − 6 = 18; distances: 18 − 2
  = 16. With Hayati's β2, β3 in place of d3, d4 the last loss goes: 24, 20, 18.
"""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import (
    DH_ALL,
    UR5_HAYATI_FREE,
    generic_6r,
    random_poses,
    se4300,
    se4300_truth,
    ur5,
)

from wirecal.identification import (
    DistanceModel,
    PositionModel,
    analyse_identifiability,
    calibrate,
)
from wirecal.kinematics import tcp_positions

SE4300_POSITION_BASE = {
    "j1.a",
    "j1.d",
    "j1.alpha",
    "j1.theta",
    "j2.a",
    "j2.d",
    "j2.alpha",
    "j2.theta",
    "j3.a",
    "j3.alpha",
    "j3.theta",
    "j5.a",
}
FRAME = {"rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz"}
#: With the frame free, rig.z ≡ j1.d and rig.rz ≡ j1.theta: the frame's side is identified
#: (the robot keeps its base convention), so j1.d and j1.theta leave the base set.
FRAME_TRADES = {"j1.d", "j1.theta"}
COEF_ATOL = 1e-9  # [m/m, m/rad or rad/rad]


def _models(robot, n=50, seed=5, limits=None):
    rng = np.random.default_rng(seed)
    q = random_poses(robot.limits if limits is None else limits, n, rng)
    p = tcp_positions(robot, q)
    return {
        "position": PositionModel.build(robot, q, p),
        "distance": DistanceModel.build(robot, q, p, pairs="consecutive"),
        "distance-all": DistanceModel.build(robot, q, p, pairs="all"),
    }


def _analyse(model, free, fix=None):
    mask = model.layout.mask(free=free, fix=fix)
    return analyse_identifiability(model.structural_jacobian(model.x0), model.layout, mask)


def _identified(model, ident) -> set[str]:
    return set(model.layout.names_where(ident.identifiable))


def _combinations(ident) -> dict[str, dict[str, float]]:
    return {f.name: f.combination for f in ident.fixed}


# -- SE4300 ----------------------------------------------------------------------------------------


def test_se4300_position_with_known_frame_identifies_12_of_20_dh_parameters():
    model = _models(se4300())["position"]
    ident = _analyse(model, (*DH_ALL, "rig.*"), fix="rig.*")
    assert ident.rank == 12
    assert _identified(model, ident) == SE4300_POSITION_BASE


def test_se4300_position_with_free_frame_identifies_16():
    model = _models(se4300())["position"]
    ident = _analyse(model, (*DH_ALL, "rig.*"))
    assert ident.rank == 16
    assert _identified(model, ident) == (SE4300_POSITION_BASE - FRAME_TRADES) | FRAME
    combos = _combinations(ident)
    # the frame starts at the identity: rig.z is a translation along z0, rig.rz a turn about
    # it; the frame's parameter wins, the robot's is reported through it
    assert combos["j1.d"].keys() == {"rig.z"}
    np.testing.assert_allclose(combos["j1.d"]["rig.z"], -1.0, atol=COEF_ATOL)
    assert combos["j1.theta"].keys() == {"rig.rz"}
    np.testing.assert_allclose(combos["j1.theta"]["rig.rz"], -1.0, atol=COEF_ATOL)


@pytest.mark.parametrize("kind", ["distance", "distance-all"])
def test_se4300_distance_models_identify_10(kind):
    model = _models(se4300())[kind]
    ident = _analyse(model, DH_ALL)
    assert ident.rank == 10
    assert _identified(model, ident) == SE4300_POSITION_BASE - {"j1.d", "j1.theta"}
    combos = _combinations(ident)
    for name in ("j1.d", "j1.theta", "j5.d", "j5.alpha", "j5.theta"):
        assert combos[name] == {}, name
    # θ4 moves the TCP by −0.225 z0 (invisible to distances) − 0.16 x1
    assert combos["j4.theta"].keys() == {"j1.a"}
    np.testing.assert_allclose(combos["j4.theta"]["j1.a"], -0.16, atol=COEF_ATOL)


def test_se4300_position_combinations_have_the_hand_derived_coefficients():
    model = _models(se4300())["position"]
    combos = _combinations(_analyse(model, (*DH_ALL, "rig.*"), fix="rig.*"))
    expected = {
        "j3.d": {"j2.d": 1.0},
        "j4.d": {"j2.d": 1.0},
        "j4.a": {"j1.a": 1.0},
        "j5.d": {"j1.d": 1.0},
        "j4.alpha": {"j2.d": 0.16},
        "j4.theta": {"j1.d": -0.225, "j1.a": -0.16},
        "j5.alpha": {},
        "j5.theta": {},
    }
    assert combos.keys() == expected.keys()
    for name, combo in expected.items():
        assert combos[name].keys() == combo.keys(), name
        for base, c in combo.items():
            np.testing.assert_allclose(combos[name][base], c, atol=COEF_ATOL, err_msg=name)


def test_se4300_calibration_reports_j4_a_only_as_j1_a_plus_j4_a():
    # the paper's Table 2 "multiple solutions": a1 and a4 trade, a1 + a4 stays
    robot = se4300()
    rng = np.random.default_rng(8)
    q = random_poses(robot.limits, 50, rng)
    model = PositionModel.build(robot, q, tcp_positions(se4300_truth(), q))
    # the tool fixed as in the paper (the flange is the TCP); free, it adds tool.y
    result = calibrate(model, fix=["rig.*", "tool.*"])
    assert result.identifiability.rank == 12
    j4a = next(f for f in result.identifiability.fixed if f.name == "j4.a")
    assert "j1.a + j4.a" in j4a.describe()
    assert any("j1.a + j4.a" in m for m in result.identifiability.messages())


def test_frame_rotation_partners_follow_the_start_translation():
    # ∂r/∂rig.rz = e_z × (p − t) = −∂r/∂θ1·… : with the frame translated by t the rz column
    # is −(θ1 column) + t_y·(rig.x column) − t_x·(rig.y column), so the θ1 column (the
    # robot's side, fixed) is −(rz column) + t_y·(rig.x) − t_x·(rig.y) likewise.
    robot = se4300()
    rng = np.random.default_rng(9)
    q = random_poses(robot.limits, 50, rng)
    p = tcp_positions(robot, q)
    start = np.array([1.2, -0.7, 0.3, 0.0, 0.0, 0.0])
    model = PositionModel.build(robot, q, p - start[:3], rig2base=start)
    combo = _combinations(_analyse(model, (*DH_ALL, "rig.*")))["j1.theta"]
    assert combo.keys() == {"rig.rz", "rig.x", "rig.y"}
    np.testing.assert_allclose(
        [combo["rig.rz"], combo["rig.x"], combo["rig.y"]], [-1.0, -0.7, -1.2], atol=COEF_ATOL
    )


# -- 6-axis arms -----------------------------------------------------------------------------------

UR5_LIMITS = np.tile([-np.pi, np.pi], (6, 1))


@pytest.mark.parametrize(
    ("free", "frame_free", "kind", "count"),
    [
        (DH_ALL, False, "position", 18),
        (DH_ALL, True, "position", 22),
        (DH_ALL, False, "distance", 16),
        (DH_ALL, False, "distance-all", 16),
        (UR5_HAYATI_FREE, False, "position", 20),
        (UR5_HAYATI_FREE, True, "position", 24),
        (UR5_HAYATI_FREE, False, "distance", 18),
        (UR5_HAYATI_FREE, False, "distance-all", 18),
    ],
)
def test_ur5_identifiable_counts(free, frame_free, kind, count):
    model = _models(ur5(), limits=UR5_LIMITS)[kind]
    ident = _analyse(model, free + (("rig.*",) if frame_free else ()))
    assert ident.rank == count
    lost = {"j5.alpha", "j5.theta", "j6.alpha", "j6.theta"}
    if free == DH_ALL:
        lost |= {"j3.d", "j4.d"}
    if kind != "position":
        lost |= {"j1.d", "j1.theta"}
    if frame_free:
        lost |= FRAME_TRADES
    free_names = set(model.layout.names_where(model.layout.mask(free=free)))
    expected = free_names - lost
    if frame_free:
        expected |= FRAME
    assert _identified(model, ident) == expected


def test_ur5_wrist_combinations_have_the_hand_derived_coefficients():
    model = _models(ur5(), limits=UR5_LIMITS)["position"]
    combos = _combinations(_analyse(model, DH_ALL))
    d6 = 0.0823  # [m]
    expected = {
        "j3.d": {"j2.d": 1.0},
        "j4.d": {"j2.d": 1.0},
        "j5.alpha": {"j5.d": d6},
        "j5.theta": {"j5.a": -d6},
        "j6.alpha": {},
        "j6.theta": {},
    }
    assert combos.keys() == expected.keys()
    for name, combo in expected.items():
        assert combos[name].keys() == combo.keys(), name
        for base, c in combo.items():
            np.testing.assert_allclose(combos[name][base], c, atol=COEF_ATOL, err_msg=name)


@pytest.mark.parametrize(
    ("frame_free", "kind", "count"),
    [
        (True, "position", 27),
        (False, "position", 23),
        (False, "distance", 21),
        (False, "distance-all", 21),
    ],
)
def test_generic_6r_reaches_the_classical_count(frame_free, kind, count):
    model = _models(generic_6r())[kind]
    ident = _analyse(model, DH_ALL + (("rig.*",) if frame_free else ()))
    assert ident.rank == count
    lost = {"j6.alpha"} | (FRAME_TRADES if frame_free else set())
    if kind != "position":
        lost |= {"j1.d", "j1.theta"}
    combos = _combinations(ident)
    assert combos.keys() == lost
    assert combos["j6.alpha"] == {}


def test_rank_gap_separates_the_base_set_clearly():
    # exact dependences: the singular values past the rank are round-off
    model = _models(se4300())["position"]
    ident = _analyse(model, DH_ALL, fix=None)
    assert ident.rank == 12
    assert ident.gap > 1e8
    assert np.isfinite(ident.condition) and ident.condition >= 1.0


def test_user_mask_is_applied_before_the_analysis():
    # with j1.a fixed by the user, j4.a carries the radial offset in its place
    model = _models(se4300())["position"]
    ident = _analyse(model, DH_ALL, fix=["j1.a"])
    assert ident.rank == 12
    identified = _identified(model, ident)
    assert "j4.a" in identified and "j1.a" not in identified
    assert not ident.free[model.layout.index("j1.a")]
    assert "j1.a" not in _combinations(ident)


def test_a_parameter_without_effect_is_described_as_such():
    model = _models(se4300())["distance"]
    fixed = {f.name: f for f in _analyse(model, DH_ALL).fixed}
    assert fixed["j1.d"].describe() == "j1.d does not affect the measurements: fixed at nominal"
    assert "j4.a is not identifiable on its own: it enters only as j1.a + j4.a" == (
        fixed["j4.a"].describe()
    )
