"""The ``wire`` and ``point-distance`` models on noise-free data: analytic Jacobians (every
robot and every wire parameter), known truth on the SE4300 and the UR5, missing readings, the
identifiable counts, and bad input.

Counts, derived by hand (standard DH, the base sets of ``test_identifiability_counts``):

* ``wire`` on a 3-wire rig (S1) or the multiplexed rig (S3), default free set (DH, rig.*,
  w*.offset): three readings per pose fix the point in the rig frame, so the robot and
  placement part is the position model with the frame free — SE4300 16, UR5 22 (Hayati 24),
  generic 6R 27 — and each offset adds one (a constant on one wire's reading is no motion of
  the TCP): SE4300 19, UR5 25 (Hayati 27). Lost: j1.d ≡ rig.z (a translation along z0) and
  j1.theta ≡ rig.rz (a turn about z0, plus rig.x/rig.y through the lever of the placement);
  the instrument's side of each tie is the one identified.
* ``point-distance`` on the 1D rig (S2), P_o = w1.anchor.* and w1.offset free: a distance to
  a point is blind to translations of the TCP cloud and P_o together (only the z one is a
  robot parameter: j1.d ≡ w1.anchor.z, the anchor's identified) and to turns about axes
  through P_o (the one about z0 is j1.theta + a motion of P_o; the pulley's fixed swivel
  axis breaks it only through the wrap arc, hence j1.theta is fixed by default). So: the
  known-frame position set minus j1.theta, plus 3 + 1, minus j1.d: SE4300 12 − 1 + 4 − 1 =
  14, UR5 18 − 1 + 3 = 20 (Hayati 22). With j1.theta freed it comes back (15, 21, 23) as a
  weak direction.
"""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import (
    DH_ALL,
    UR5_HAYATI_FREE,
    kabsch,
    random_poses,
    rig_truth,
    robot_cases,
    ur5_rigs,
)

from wirecal._errors import DataError
from wirecal.geometry import pose_from_transform, transform_from_pose
from wirecal.identification import WireModel, build_model, calibrate, point_distance_model
from wirecal.kinematics import ParameterLayout, tcp_positions
from wirecal.measurement import rig_3wire, rig_readings
from wirecal.simulation import paper_rigs

MM = 1e-3  # [m]
FD_STEP = 1e-6  # central-difference step [m, rad or 1]
JAC_ATOL = 1e-8  # [m per m, m per rad, m per unit scale]
PARAM_ATOL = 1e-9  # [m or rad]
TCP_ATOL = 1e-9  # [m] (= 1e-6 mm)
N_POSES = 50
N_VALIDATION = 200

ROBOTS = {c.name: c for c in robot_cases()}
SE4300, UR5 = ROBOTS["se4300"], ROBOTS["ur5-hayati"]
RIG_NAMES = ("paper-1d", "paper-multiplexed", "paper-3wire")


def rigs_for(case):
    return paper_rigs() if case.name == "se4300" else ur5_rigs()


def is_1d(rig_name: str) -> bool:
    return rig_name == "paper-1d"


def instrument_free(rig_name: str) -> tuple[str, ...]:
    return ("w1.anchor.*", "w1.offset") if is_1d(rig_name) else ("rig.*", "w*.offset")


def build(case, rig, q, readings):
    if rig.n_wires == 1:
        return point_distance_model(case.nominal, q, readings, rig)
    return WireModel.build(case.nominal, q, readings, rig)


def central_differences(fun, x: np.ndarray, step: float = FD_STEP) -> np.ndarray:
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = step
        cols.append((fun(x + e) - fun(x - e)) / (2 * step))
    return np.stack(cols, axis=1)


def params():
    return [
        pytest.param(ROBOTS[r], w, id=f"{r}-{w}")
        for r in ("se4300", "ur5-hayati")
        for w in RIG_NAMES
    ]


# -- analytic Jacobian -----------------------------------------------------------------------------


@pytest.mark.parametrize(("case", "rig_name"), params())
def test_jacobian_matches_central_differences_for_every_robot_and_wire_parameter(case, rig_name):
    # every parameter moved off nominal: DH, beta, base, tool, placement, and each wire's
    # anchor (5 mm), offset (5 mm), scale (5e-3), axis az/el (10 mrad) and radius (5 mm)
    rng = np.random.default_rng(41)
    rig = rigs_for(case)[rig_name]
    q = random_poses(case.q_limits, 30, rng)
    model = build(case, rig, q, rig_readings(rig, tcp_positions(case.truth, q)))
    names = model.layout.names
    for field in ("offset", "scale", "axis.az", "axis.el", "radius", "anchor.x"):
        assert f"w1.{field}" in names, field
    step = np.where(model.layout.is_angle(), 10e-3, 5e-3)
    x = model.x0 + rng.normal(size=model.x0.shape) * step
    x[[k for k, n in enumerate(names) if n.endswith(".radius")]] = 0.015 + 4e-3 * rng.random()
    analytic = model.jacobian(x)
    assert analytic.shape == (model.n_residuals, len(names))
    numeric = central_differences(model.residuals, x)
    np.testing.assert_allclose(analytic, numeric, rtol=0, atol=JAC_ATOL)  # [m/m, m/rad]


@pytest.mark.parametrize(("case", "rig_name"), params())
def test_jacobian_at_nominal_matches_central_differences(case, rig_name):
    rng = np.random.default_rng(42)
    rig = rigs_for(case)[rig_name]
    q = random_poses(case.q_limits, 20, rng)
    model = build(case, rig, q, rig_readings(rig, tcp_positions(case.truth, q)))
    numeric = central_differences(model.residuals, model.x0)
    np.testing.assert_allclose(model.jacobian(model.x0), numeric, rtol=0, atol=JAC_ATOL)


def test_offset_and_scale_columns_are_one_and_the_raw_length():
    # l = offset + scale · raw: ∂r/∂offset = −1, ∂r/∂scale = −raw (residual = measured − model);
    # with r = 0 the raw length is |P − A|, computed here from the TCP directly
    rig = rig_3wire(0.5, 0.0, rig2base=(1.6, 0.0, -1.4, 0.0, 0.0, 0.0))
    rng = np.random.default_rng(43)
    q = random_poses(SE4300.q_limits, 7, rng)
    tcp = tcp_positions(SE4300.nominal, q)
    model = WireModel.build(SE4300.nominal, q, rig_readings(rig, tcp), rig)
    jac = model.jacobian(model.x0).reshape(7, 3, -1)
    anchors_base = rig.to_base(np.array([w.anchor for w in rig.wires]))
    raw = np.linalg.norm(tcp[:, None, :] - anchors_base[None], axis=2)  # (7, 3)
    for i, w in enumerate(rig.wires):
        np.testing.assert_allclose(jac[:, i, model.layout.index(f"{w.name}.offset")], -1.0)
        np.testing.assert_allclose(
            jac[:, i, model.layout.index(f"{w.name}.scale")], -raw[:, i], atol=1e-12
        )  # [m]


# -- noise-free known truth ----------------------------------------------------------------------


#: Instrument errors of the 3-wire and multiplexed truths. None on rig.rz: it is not
#: identifiable (a turn about z0, i.e. j1.theta, plus rig.x and rig.y through the lever of
#: the placement), and that combination is exact only to first order for a turn (1 mrad at
#: a 1.6 m lever leaves 1.6·(1e-3)²/2 ≈ 8e-7 m).
RIG_TRUE_ERRORS = ("rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "w*.offset")


def truth_of(case, rig_name, rng):
    """(true robot, nominal rig, true rig) with 1 mm / 1 mrad instrument errors."""
    rig = rigs_for(case)[rig_name]
    patterns = instrument_free(rig_name) if is_1d(rig_name) else RIG_TRUE_ERRORS
    true_rig = rig_truth(rig, patterns, rng)
    return case.truth, rig, true_rig


def fit_exact(case, rig_name, seed=3, n=N_POSES):
    rng = np.random.default_rng(seed)
    truth, rig, true_rig = truth_of(case, rig_name, rng)
    q = random_poses(case.q_limits, n, rng)
    readings = rig_readings(true_rig, tcp_positions(truth, q))
    model = build(case, rig, q, readings)
    # point-distance: j1.theta freed (weak but exact) since the UR5 truth turns it
    free = (*case.free, *instrument_free(rig_name))
    result = calibrate(model, free=free, method="lm")
    x_true = np.concatenate([truth.parameter_vector(), true_rig.parameter_values()])
    return model, result, x_true, true_rig, rng


def _frame_absorbs_base(result, x_true):
    """The truth with the errors of j1.d / j1.theta moved, exactly, into the instrument when
    the instrument's side of the tie is identified (the frame wins): ``Rz(θ+δθ) Tz(d+δd) =
    Rz(δθ) Tz(δd) Rz(θ) Tz(d)``, so the robot with nominal d1, θ1 sees the instrument moved
    by ``M = Tz(−δd) Rz(−δθ)``: the placement becomes ``M·rig2base``; a single wire's
    anchor (placement fixed) moves by M in the base frame."""
    layout, x0 = result.layout, result.model.x0
    ident = dict(zip(layout.names, result.identifiability.identifiable, strict=True))
    x = x_true.copy()
    i_d, i_t = layout.index("j1.d"), layout.index("j1.theta")
    dd = 0.0 if ident["j1.d"] else x[i_d] - x0[i_d]
    dt = 0.0 if ident["j1.theta"] else x[i_t] - x0[i_t]
    x[i_d] -= dd
    x[i_t] -= dt
    motion = transform_from_pose([0, 0, -dd, 0, 0, 0]) @ transform_from_pose([0, 0, 0, 0, 0, -dt])
    rig_idx = [layout.index(f"rig.{c}") for c in ("x", "y", "z", "rx", "ry", "rz")]
    placement = transform_from_pose(x[rig_idx])
    if ident.get("rig.z") or ident.get("rig.rz"):
        x[rig_idx] = pose_from_transform(motion @ placement)
        return x
    for name in (n for n in layout.names if n.endswith(".anchor.z") and ident[n]):
        idx = [layout.index(name[:-1] + c) for c in "xyz"]
        a_base = placement @ np.append(x[idx], 1.0)
        x[idx] = (np.linalg.inv(placement) @ (motion @ a_base))[:3]
    return x


def expected_from_combinations(result, x_true):
    layout, x_nom = result.layout, result.model.x0
    x_true = _frame_absorbs_base(result, x_true)
    expected = x_true.copy()
    for fixed in result.identifiability.fixed:
        k = layout.index(fixed.name)
        for base_name, c in fixed.combination.items():
            expected[layout.index(base_name)] += c * (x_true[k] - x_nom[k])
    return expected


@pytest.mark.parametrize(("case", "rig_name"), params())
def test_noise_free_fit_leaves_no_residual(case, rig_name):
    _, result, _, _, _ = fit_exact(case, rig_name)
    assert result.success, result.message
    assert result.before.rms > 1e-4  # [m]: the errors are visible
    assert result.after.max_abs < 1e-10  # [m]


@pytest.mark.parametrize(("case", "rig_name"), params())
def test_identifiable_parameters_are_recovered_through_their_combinations(case, rig_name):
    _, result, x_true, _, _ = fit_exact(case, rig_name)
    ident = result.identifiability.identifiable
    expected = expected_from_combinations(result, x_true)
    np.testing.assert_allclose(
        result.x[ident],
        expected[ident],
        rtol=0,
        atol=PARAM_ATOL,
        err_msg=str(result.identified_names),
    )  # [m, rad]
    np.testing.assert_array_equal(result.x[~ident], result.model.x0[~ident])


@pytest.mark.parametrize(("case", "rig_name"), params())
def test_tcp_relative_to_the_instrument_equals_the_truth_on_200_new_poses(case, rig_name):
    # the models see the TCP only relative to the instrument: rig.z/w1.anchor.z trade with
    # j1.d (and rig.rz with j1.theta), so compare TCP − P_o in the rig frame of each model
    model, result, _, true_rig, rng = fit_exact(case, rig_name)
    q_val = random_poses(case.q_limits, N_VALIDATION, rng)
    rig_id = model.rig_at(result.x)
    ref_id, ref_true = np.array(rig_id.wires[0].anchor), np.array(true_rig.wires[0].anchor)
    seen = rig_id.to_rig(tcp_positions(result.robot, q_val)) - ref_id
    truth = true_rig.to_rig(tcp_positions(case.truth, q_val)) - ref_true
    np.testing.assert_allclose(seen, truth, rtol=0, atol=TCP_ATOL)  # [m]
    # the same statement as a rigid motion of the base-frame TCPs (a Kabsch fit here)
    ident_tcp, true_tcp = tcp_positions(result.robot, q_val), tcp_positions(case.truth, q_val)
    r, t = kabsch(true_tcp, ident_tcp)
    np.testing.assert_allclose(ident_tcp, true_tcp @ r.T + t, rtol=0, atol=TCP_ATOL)  # [m]


def test_se4300_point_distance_gives_the_paper_values_shifted_by_the_anchor_height_by_hand():
    # Table 2 vs Table 3: a1 + a4 = 392 + 220 − 225 = 387 mm, d5 acts like d1: +2 mm. The
    # true P_o sits 3 mm higher than the rig file says; w1.anchor.z and j1.d enter only
    # together and the instrument's side is identified: the data see TCP − P_o, so with
    # j1.d (and j5.d) nominal the TCP sits 2 mm low and P_o with it: w1.anchor.z = 3 − 2 =
    # +1 mm. The anchor's x, y error (+1, −2 mm) and the offset error (+0.5 mm) come back
    # as such. Rank 14 of the DH set, + tool.y (the tool is free by default: an offset
    # along y5, which no DH parameter of the palletizer gives; tool.x ≡ j5.a, tool.z ≡ j1.d).
    rig = paper_rigs()["paper-1d"]
    layout = ParameterLayout(rig.parameter_names)
    x = rig.parameter_values()
    for name, dx in {"w1.anchor.x": 1e-3, "w1.anchor.y": -2e-3, "w1.anchor.z": 3e-3}.items():
        x[layout.index(name)] += dx
    x[layout.index("w1.offset")] += 0.5e-3
    true_rig = rig.with_parameters(x)
    rng = np.random.default_rng(44)
    q = random_poses(SE4300.q_limits, N_POSES, rng)
    model = point_distance_model(
        SE4300.nominal, q, rig_readings(true_rig, tcp_positions(SE4300.truth, q)), rig
    )
    result = calibrate(model)
    assert result.identifiability.rank == 15
    v = result.values()
    for name, mm in {"j1.a": 387.0, "j2.a": 1218.0, "j3.a": 1303.0}.items():
        np.testing.assert_allclose(v[name], mm * MM, atol=PARAM_ATOL, err_msg=name)  # [m]
    np.testing.assert_allclose(v["j1.d"], 0.0, atol=0)  # nominal: the frame took the tie
    np.testing.assert_allclose(v["w1.anchor.x"], 1e-3, atol=PARAM_ATOL)  # [m]
    np.testing.assert_allclose(v["w1.anchor.y"], -2e-3, atol=PARAM_ATOL)  # [m]
    np.testing.assert_allclose(v["w1.anchor.z"], 1e-3, atol=PARAM_ATOL)  # [m]
    np.testing.assert_allclose(v["w1.offset"], 0.5e-3, atol=PARAM_ATOL)  # [m]


# -- missing readings -----------------------------------------------------------------------------


def _multiplexed_with_gaps(seed=45, n=60):
    rng = np.random.default_rng(seed)
    rig = paper_rigs()["paper-multiplexed"]
    true_rig = rig_truth(rig, RIG_TRUE_ERRORS, rng)
    q = random_poses(SE4300.q_limits, n, rng)
    readings = rig_readings(true_rig, tcp_positions(SE4300.truth, q))
    gaps = rng.random(readings.shape) < 0.3  # routings not taken at that pose
    gaps[5] = True  # a pose with no reading at all
    readings[gaps] = np.nan
    return rig, true_rig, q, readings, gaps


def test_missing_readings_drop_out_row_by_row():
    rig, _, q, readings, gaps = _multiplexed_with_gaps()
    model = WireModel.build(SE4300.nominal, q, readings, rig)
    assert model.n_residuals == int((~gaps).sum())
    # residual of each measured reading = measured − nominal prediction (computed here)
    predicted = rig_readings(rig, tcp_positions(SE4300.nominal, q))
    pose, wire = np.nonzero(~gaps)
    np.testing.assert_array_equal(model.row_pose, pose)
    np.testing.assert_allclose(
        model.residuals(model.x0), readings[pose, wire] - predicted[pose, wire], atol=1e-12
    )  # [m]
    assert np.all(np.isfinite(model.jacobian(model.x0)))
    assert 5 not in model.row_pose


def test_missing_readings_still_give_the_truth():
    rig, true_rig, q, readings, _ = _multiplexed_with_gaps()
    model = WireModel.build(SE4300.nominal, q, readings, rig)
    result = calibrate(model, method="lm")
    assert result.identifiability.rank == 20  # 19 with the DH set, + tool.y (free by default)
    assert result.after.max_abs < 1e-10  # [m]
    x_true = np.concatenate([SE4300.truth.parameter_vector(), true_rig.parameter_values()])
    ident = result.identifiability.identifiable
    expected = expected_from_combinations(result, x_true)
    np.testing.assert_allclose(result.x[ident], expected[ident], rtol=0, atol=PARAM_ATOL)
    assert np.isnan(result.after.per_pose_rms[5])  # nothing measured there


def test_multiplexed_rig_with_one_routing_per_pose_is_still_identifiable():
    # S3 read one routing at a time: here every pose has exactly one of the three readings
    rng = np.random.default_rng(46)
    rig = paper_rigs()["paper-multiplexed"]
    q = random_poses(SE4300.q_limits, 120, rng)
    readings = rig_readings(rig, tcp_positions(SE4300.truth, q))
    keep = rng.integers(0, 3, size=q.shape[0])
    readings[np.arange(3)[None, :] != keep[:, None]] = np.nan
    result = calibrate(WireModel.build(SE4300.nominal, q, readings, rig), method="lm")
    assert result.identifiability.rank == 20  # 19 with the DH set, + tool.y (free by default)
    assert result.after.max_abs < 1e-10  # [m]


# -- identifiable counts ---------------------------------------------------------------------------


def _rank(case, rig_name, free, fix=None, n=60, seed=47):
    rng = np.random.default_rng(seed)
    rig = rigs_for(case)[rig_name]
    q = random_poses(case.q_limits, n, rng)
    model = build(case, rig, q, rig_readings(rig, tcp_positions(case.nominal, q)))
    mask = model.layout.mask(free=free, fix=fix)
    from wirecal.identification import analyse_identifiability

    ident = analyse_identifiability(model.structural_jacobian(model.x0), model.layout, mask)
    return model, ident


@pytest.mark.parametrize(
    ("robot", "robot_free", "rig_name", "count"),
    [
        ("se4300", DH_ALL, "paper-3wire", 19),
        ("se4300", DH_ALL, "paper-multiplexed", 19),
        ("se4300", DH_ALL, "paper-1d", 14),
        ("ur5-hayati", DH_ALL, "paper-3wire", 25),
        ("ur5-hayati", DH_ALL, "paper-multiplexed", 25),
        ("ur5-hayati", DH_ALL, "paper-1d", 20),
        ("ur5-hayati", UR5_HAYATI_FREE, "paper-3wire", 27),
        ("ur5-hayati", UR5_HAYATI_FREE, "paper-1d", 22),
    ],
)
def test_identifiable_counts_follow_the_derivation(robot, robot_free, rig_name, count):
    case = ROBOTS[robot]
    fix = "j1.theta" if is_1d(rig_name) else None
    model, ident = _rank(case, rig_name, (*robot_free, *instrument_free(rig_name)), fix)
    assert ident.rank == count
    combos = {f.name: f.combination for f in ident.fixed}
    # the instrument's side of each tie is identified, the robot's reported through it
    if is_1d(rig_name):
        assert combos["j1.d"] == pytest.approx({"w1.anchor.z": -1.0}, abs=1e-9)
        assert "rig.z" not in combos
    else:
        assert combos["j1.d"] == pytest.approx({"rig.z": -1.0}, abs=1e-9)
        assert "rig.rz" in combos["j1.theta"]
        np.testing.assert_allclose(combos["j1.theta"]["rig.rz"], -1.0, atol=1e-9)
        identified = set(model.layout.names_where(ident.identifiable))
        assert {"w1.offset", "rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz"} <= identified


def test_default_free_sets_give_the_derived_counts():
    # WireModel: DH + tool + rig.* + offsets; point_distance_model: DH + tool + anchor +
    # offset, j1.theta fixed. The tool adds tool.y on the palletizer (an offset along y5 no
    # DH parameter gives; tool.x ≡ j5.a and tool.z ≡ j1.d are not new): one more each
    rng = np.random.default_rng(48)
    q = random_poses(SE4300.q_limits, N_POSES, rng)
    tcp = tcp_positions(SE4300.truth, q)
    counts = {}
    for name, rig in paper_rigs().items():
        model = build(SE4300, rig, q, rig_readings(rig, tcp))
        counts[name] = calibrate(model).identifiability.rank
    assert counts == {"paper-1d": 15, "paper-multiplexed": 20, "paper-3wire": 20}


@pytest.mark.parametrize(("robot", "count"), [("se4300", 15), ("ur5-hayati", 21)])
def test_freeing_j1_theta_in_point_distance_adds_one_weak_direction(robot, count):
    case = ROBOTS[robot]
    _, ident = _rank(case, "paper-1d", (*DH_ALL, *instrument_free("paper-1d")))
    assert ident.rank == count
    # identifiable only through the pulley wrap: a weak pair j1.theta / the anchor
    assert any("j1.theta" in w.components for w in ident.weak)


def test_wire_scales_are_identifiable_next_to_the_offsets():
    # l = o + s·raw: a scale change is a reading change proportional to the length, which no
    # rigid or robot motion gives on all three wires at once: +3
    _, ident = _rank(SE4300, "paper-3wire", (*DH_ALL, "rig.*", "w*.offset", "w*.scale"))
    assert ident.rank == 22


# -- bad input -------------------------------------------------------------------------------------


def test_readings_of_the_wrong_shape_are_a_data_error():
    rig = paper_rigs()["paper-3wire"]
    q = random_poses(SE4300.q_limits, 5, np.random.default_rng(49))
    with pytest.raises(DataError, match=r"expected readings with shape \(5, 3\)"):
        WireModel.build(SE4300.nominal, q, np.ones((5, 2)), rig)


def test_readings_that_are_all_missing_are_a_data_error():
    rig = paper_rigs()["paper-3wire"]
    q = random_poses(SE4300.q_limits, 5, np.random.default_rng(50))
    with pytest.raises(DataError, match=r"wire model: no readings"):
        WireModel.build(SE4300.nominal, q, np.full((5, 3), np.nan), rig)


def test_point_distance_on_a_three_wire_rig_is_a_data_error():
    rig = paper_rigs()["paper-3wire"]
    q = random_poses(SE4300.q_limits, 5, np.random.default_rng(51))
    with pytest.raises(DataError, match=r"or a ball-bar; rig 'paper-3wire' has 3 wires"):
        point_distance_model(SE4300.nominal, q, np.ones((5, 3)), rig)


def test_build_model_needs_a_rig_for_the_wire_models():
    q = random_poses(SE4300.q_limits, 5, np.random.default_rng(52))
    for kind in ("wire", "point-distance"):
        with pytest.raises(DataError, match=rf"model '{kind}' needs wire readings and the rig"):
            build_model(kind, SE4300.nominal, q, readings=np.ones((5, 1)))
