"""The paper's scenario: true robot of Table 2, rigs as the built-in files, poses in the
low-sensitivity region, exact recovery without noise, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal.io import load_rig, load_robot
from wirecal.kinematics import tcp_positions
from wirecal.measurement import WireNoise, rig_measurable
from wirecal.simulation import PAPER_SYSTEMS, paper_rigs, paper_scenario, run_system


@pytest.fixture(scope="module")
def nominal():
    return load_robot("se4300")


def test_true_robot_is_table_2_and_its_tcp_at_zero_follows_by_hand(nominal):
    scn = paper_scenario(nominal, n_cal=10, n_val=5)
    t = scn.truth.joints
    assert [j.a * 1e3 for j in t] == pytest.approx([392, 1218, 1303, 220, 0], abs=1e-9)
    assert t[4].d * 1e3 == pytest.approx(-158, abs=1e-9)
    # by hand (Table 2, all axes 0): x = a1 + a3 cos 48° + a4, z = a2 − a3 sin 48° + d5
    x = 392 + 1303 * np.cos(np.deg2rad(48)) + 220
    z = 1218 - 1303 * np.sin(np.deg2rad(48)) - 158
    tcp = tcp_positions(scn.truth, np.zeros((1, 4)))[0] * 1e3
    np.testing.assert_allclose(tcp, [x, 0.0, z], rtol=0, atol=1e-9)  # [mm]


def test_scenario_rigs_are_the_built_in_rig_files():
    for name, rig in paper_rigs().items():
        built_in = load_rig(name)
        np.testing.assert_array_equal(rig.parameter_values(), built_in.parameter_values())
        assert rig.reading_range == built_in.reading_range
        assert rig.side == built_in.side


def test_calibration_poses_lie_in_the_waist_section_around_beta_zero(nominal):
    scn = paper_scenario(nominal, seed=3)
    assert scn.q_cal.shape == (50, 4) and scn.q_val.shape == (50, 4)
    assert np.all(np.abs(np.rad2deg(scn.q_cal[:, 0])) <= 20.0)
    tcp = tcp_positions(nominal, np.vstack([scn.q_cal, scn.q_val]))
    for rig in scn.rigs.values():
        assert np.all(rig_measurable(rig, tcp, margin=0.1, min_height=0.2))


def test_same_seed_same_scenario(nominal):
    a, b = paper_scenario(nominal, seed=5), paper_scenario(nominal, seed=5)
    np.testing.assert_array_equal(a.q_cal, b.q_cal)
    np.testing.assert_array_equal(a.q_val, b.q_val)


@pytest.mark.parametrize(("system", "rig", "model"), PAPER_SYSTEMS)
def test_noise_free_scenario_recovers_the_true_robot(nominal, system, rig, model):
    scn = paper_scenario(nominal, noise=WireNoise(sigma=0.0), repeatability=0.0, repeats=1)
    out = run_system(scn, system, rig, model, np.random.default_rng(0))
    assert out.result.success
    # the truth differs from nominal only in identifiable combinations (Table 2), so the
    # identified model reproduces it: 1e-9 m = 1e-6 mm
    assert out.position_after_registered.max() < 1e-9
    assert out.position_after.max() < 1e-9
    assert out.position_before.mean() > 1e-3  # the nominal is millimetres off
