"""ISO 9283 pose and distance characteristics against cases worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.evaluation import distance_characteristics, pose_accuracy, pose_repeatability

MM = 1e-3

# Pose A: commanded (1, 0, 2) mm; cycles (1,0,0), (3,0,0), (2,1,0), (2,−1,0) mm.
# Pose B: commanded (0, 0, 0) mm; cycles (0,0,0), (0,0,0), (0,0,0), (4,0,0) mm.
COMMANDED = np.array([[1.0, 0.0, 2.0], [0.0, 0.0, 0.0]]) * MM
ATTAINED = (
    np.array(
        [
            [[1.0, 0, 0], [3, 0, 0], [2, 1, 0], [2, -1, 0]],
            [[0.0, 0, 0], [0, 0, 0], [0, 0, 0], [4, 0, 0]],
        ]
    )
    * MM
)


def test_pose_accuracy_matches_hand_arithmetic():
    # A: x̄ = (1+3+2+2)/4 = 2, ȳ = (0+0+1−1)/4 = 0, z̄ = 0 → AP = (2−1, 0−0, 0−2) = (1, 0, −2),
    #    AP_P = sqrt(1 + 0 + 4) = sqrt(5).
    # B: x̄ = 4/4 = 1, ȳ = z̄ = 0 → AP = (1, 0, 0), AP_P = 1.
    ap = pose_accuracy(COMMANDED, ATTAINED)
    np.testing.assert_allclose(ap.mean_position, [[2, 0, 0], [1, 0, 0]] * np.array(MM), atol=1e-15)
    np.testing.assert_allclose(ap.ap_x, [1 * MM, 1 * MM], atol=1e-15)  # m
    np.testing.assert_allclose(ap.ap_y, [0.0, 0.0], atol=1e-15)  # m
    np.testing.assert_allclose(ap.ap_z, [-2 * MM, 0.0], atol=1e-15)  # m
    np.testing.assert_allclose(ap.ap_p, [np.sqrt(5) * MM, 1 * MM], atol=1e-15)  # m


def test_pose_repeatability_matches_hand_arithmetic():
    # A: barycentre (2,0,0); l_j = 1, 1, 1, 1 → l̄ = 1, S_l = 0, RP = 1 mm.
    # B: barycentre (1,0,0); l_j = 1, 1, 1, 3 → l̄ = 6/4 = 1.5; deviations −.5, −.5, −.5, 1.5,
    #    squares sum .75 + 2.25 = 3, /(n−1) = 3/3 = 1 → S_l = 1; RP = 1.5 + 3·1 = 4.5 mm.
    rp = pose_repeatability(ATTAINED)
    np.testing.assert_allclose(rp.l_mean, [1 * MM, 1.5 * MM], atol=1e-15)  # m
    np.testing.assert_allclose(rp.s_l, [0.0, 1 * MM], atol=1e-15)  # m
    np.testing.assert_allclose(rp.rp, [1 * MM, 4.5 * MM], atol=1e-15)  # m


def test_one_pose_may_be_given_as_a_two_dimensional_array():
    ap = pose_accuracy(COMMANDED[0], ATTAINED[0])
    np.testing.assert_allclose(ap.ap_p, [np.sqrt(5) * MM], atol=1e-15)  # m
    rp = pose_repeatability(ATTAINED[1].tolist())
    np.testing.assert_allclose(rp.rp, [4.5 * MM], atol=1e-15)  # m


def test_distance_accuracy_and_repeatability_match_hand_arithmetic():
    # P_c1 = (0,0,0), P_c2 = (3,4,0) mm → D_c = 5 mm, D_c(x,y,z) = P_c1 − P_c2 = (−3,−4,0).
    # P_1j = 0; P_2j = (3,4,0), (0,6,0), (0,0,7) → D_j = 5, 6, 7; D̄ = 6; AD = 6 − 5 = 1 mm.
    # S_D = sqrt(((5−6)² + 0 + (7−6)²)/2) = 1 → RD = 3 mm.
    # D_xj = x_1j − x_2j = −3, 0, 0 → D̄_x = −1 → AD_x = −1 − (−3) = 2;
    # D_yj = −4, −6, 0 → D̄_y = −10/3 → AD_y = −10/3 + 4 = 2/3;
    # D_zj = 0, 0, −7 → D̄_z = −7/3 → AD_z = −7/3.
    # RD_x: deviations of (−3, 0, 0) from −1 are −2, 1, 1 → 6/2 = 3 → RD_x = 3·sqrt(3);
    # RD_y: (−4, −6, 0) − (−10/3) = −2/3, −8/3, 10/3 → (4 + 64 + 100)/9/2 = 28/3
    #       → RD_y = 3·sqrt(28/3); RD_z: (0, 0, −7) + 7/3 → (49+49+196)/9/2 = 49/3 → 3·sqrt(49/3).
    c1, c2 = np.zeros(3), np.array([3.0, 4.0, 0.0]) * MM
    a1 = np.zeros((3, 3))
    a2 = np.array([[3.0, 4, 0], [0, 6, 0], [0, 0, 7]]) * MM
    d = distance_characteristics(c1, c2, a1, a2)
    np.testing.assert_allclose(d.d_c, [5 * MM], atol=1e-15)  # m
    np.testing.assert_allclose(d.d_mean, [6 * MM], atol=1e-15)  # m
    np.testing.assert_allclose(d.ad, [1 * MM], atol=1e-15)  # m
    np.testing.assert_allclose(d.ad_xyz, [[2 * MM, 2 / 3 * MM, -7 / 3 * MM]], atol=1e-15)  # m
    np.testing.assert_allclose(d.rd, [3 * MM], atol=1e-15)  # m
    expected_rd_xyz = 3 * np.sqrt([3.0, 28 / 3, 49 / 3]) * MM
    np.testing.assert_allclose(d.rd_xyz, [expected_rd_xyz], atol=1e-15)  # m


def test_unequal_cycles_name_the_pose():
    attained = [ATTAINED[0], ATTAINED[1][:3]]
    with pytest.raises(DataError, match="attained pose 2 has 3 cycles but pose 1 has 4"):
        pose_accuracy(COMMANDED, attained)
    with pytest.raises(DataError, match="attained pose 2 has 3 cycles but pose 1 has 4"):
        pose_repeatability(attained)


def test_distance_characteristics_reject_pairs_of_unequal_cycles():
    with pytest.raises(DataError, match="pose 1 of each pair has 3 cycles but pose 2 has 2"):
        distance_characteristics(np.zeros(3), np.ones(3), np.zeros((3, 3)), np.zeros((2, 3)))


def test_distance_characteristics_reject_commanded_of_different_shapes():
    with pytest.raises(DataError, match=r"same shape, got \(1, 3\) and \(2, 3\)"):
        distance_characteristics(
            np.zeros(3), np.ones((2, 3)), np.zeros((3, 3)), np.zeros((2, 3, 3))
        )


def test_repeatability_needs_two_cycles():
    with pytest.raises(DataError, match="need at least 2 cycles per pose, got 1"):
        pose_repeatability(np.zeros((1, 1, 3)))


def test_commanded_and_attained_must_have_the_same_number_of_poses():
    with pytest.raises(DataError, match=r"expected cycles for 2 commanded pose\(s\), got 1"):
        pose_accuracy(COMMANDED, ATTAINED[:1])


def test_commanded_of_wrong_shape_is_rejected():
    with pytest.raises(DataError, match=r"commanded: expected shape \(3,\) or \(n_poses, 3\)"):
        pose_accuracy(np.zeros((2, 2)), ATTAINED)


def test_attained_of_wrong_shape_names_the_pose():
    with pytest.raises(DataError, match=r"attained pose 2: expected shape \(n_cycles, 3\)"):
        pose_accuracy(COMMANDED, [np.zeros((4, 3)), np.zeros((4, 2))])


def test_non_finite_attained_value_names_pose_and_cycle():
    bad = ATTAINED.copy()
    bad[1, 2, 0] = np.nan
    with pytest.raises(DataError, match="attained pose 2, cycle 3: not finite"):
        pose_accuracy(COMMANDED, bad)


def test_non_finite_commanded_value_names_the_pose():
    bad = COMMANDED.copy()
    bad[1, 1] = np.inf
    with pytest.raises(DataError, match="commanded pose 2: not finite"):
        pose_accuracy(bad, ATTAINED)


def test_empty_attained_is_rejected():
    with pytest.raises(DataError, match="attained: no poses given"):
        pose_repeatability([])
