"""The identification Jacobian of a pose set and what a chosen set predicts."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal import DataError
from wirecal.io import load_rig, load_robot
from wirecal.planning import assess_design, candidate_poses, design_jacobian


@pytest.fixture(scope="module")
def se4300():
    return load_robot("se4300")


def test_position_data_identify_12_of_the_20_dh_parameters_of_the_se4300(se4300):
    # DESIGN.md section 4: "For the SE4300 with position data 12 of the 20 DH parameters"
    c = candidate_poses(se4300, None, 200, np.random.default_rng(0))
    d = design_jacobian("position", se4300, c.q)
    dh = [n for n in d.names if n.startswith("j") and not n.endswith(".beta")]
    # frame free (the default): j1.d and j1.theta trade with rig.z and rig.rz, whose side is
    # identified, and j5.a with tool.x (the tool is free by default): 12 − 3 = 9 DH
    assert len(dh) == 9
    assert {"tool.x", "rig.z", "rig.rz"} <= set(d.names)
    assert d.blocks.shape == (200, 3, len(d.names))
    assert any("j1.a + j4.a" in m for m in d.messages)


def test_wire_model_blocks_have_one_row_per_wire(se4300):
    rig = load_rig("paper-3wire")
    c = candidate_poses(se4300, rig, 100, np.random.default_rng(1))
    d = design_jacobian("wire", se4300, c.q, rig)
    assert d.blocks.shape[:2] == (100, 3)
    assert {"w1.offset", "rig.x"} <= set(d.names)


def test_predicted_std_scales_with_sigma_and_with_one_over_root_repeats(se4300):
    rig = load_rig("paper-multiplexed")
    c = candidate_poses(se4300, rig, 120, np.random.default_rng(2))
    q, qv = c.q[:60], c.q[60:]
    a = assess_design("wire", se4300, q, rig, 1e-4, qv)
    b = assess_design("wire", se4300, q, rig, 2e-4, qv)
    twice = assess_design("wire", se4300, np.vstack([q, q]), rig, 1e-4, qv)
    np.testing.assert_allclose(b.std, 2 * a.std, rtol=1e-9)  # linear in σ
    np.testing.assert_allclose(b.predicted_rms, 2 * a.predicted_rms, rtol=1e-9)
    np.testing.assert_allclose(twice.std, a.std / np.sqrt(2), rtol=1e-6)  # JᵀJ doubles
    assert not a.rank_deficient and a.indices.O3 > 0


def test_distance_models_are_planned_on_position_rows_and_assessed_on_pairs(se4300):
    c = candidate_poses(se4300, None, 80, np.random.default_rng(3))
    d = design_jacobian("distance", se4300, c.q)
    assert d.selection_kind == "position"
    a = assess_design(
        "distance", se4300, c.q[:40], None, 1e-4, c.q[40:], expected_names=d.model_names
    )
    # DESIGN.md §4: 10 DH with consecutive distances; j5.a now enters as the tool's tool.x
    assert len([n for n in d.model_names if n.startswith("j")]) == 9
    assert {"tool.x", "tool.y"} <= set(d.model_names)
    assert not any(n.startswith("rig.") for n in a.names) and not a.rank_deficient


def test_design_arguments_are_checked(se4300):
    q = np.zeros((5, 4))
    with pytest.raises(DataError, match="model must be one of position"):
        design_jacobian("tracker", se4300, q)
    with pytest.raises(DataError, match="needs a wire rig"):
        design_jacobian("wire", se4300, q)
    with pytest.raises(DataError, match=r"sigma .* must be > 0 m"):
        assess_design("position", se4300, q, None, 0.0, q)
