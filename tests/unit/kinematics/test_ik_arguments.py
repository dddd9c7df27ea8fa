"""IK argument checks: per-target arrays of the wrong length, a bad elbow, NaN starts."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.io import load_robot
from wirecal.kinematics import ik_numeric, ik_se4300, tcp_positions


@pytest.fixture(scope="module")
def se4300():
    robot = load_robot("se4300")
    q = np.zeros((3, 4))
    return robot, q, tcp_positions(robot, q)


def test_yaw_needs_one_value_per_target(se4300):
    robot, q, p = se4300
    with pytest.raises(DataError, match=r"yaw: expected finite values of shape \(3,\)"):
        ik_numeric(robot, p, yaw=[0.0, 0.1], q0=q)
    with pytest.raises(DataError, match=r"flange_yaw: expected finite values of shape \(3,\)"):
        ik_se4300(robot, p, [0.0, 0.1])


def test_elbow_is_plus_or_minus_one(se4300):
    robot, _, p = se4300
    with pytest.raises(DataError, match="elbow: expected"):
        ik_se4300(robot, p, elbow=0)


def test_nan_start_is_refused(se4300):
    robot, q, p = se4300
    with pytest.raises(
        DataError, match=r"q0 \(start values\) must be finite numbers \[rad or m\]; row 0"
    ):
        ik_numeric(robot, p, q0=np.full_like(q, np.nan))


def test_closed_form_marks_its_solutions_ok_only_where_they_reach_the_target(se4300):
    robot, _, p = se4300
    res = ik_se4300(robot, p)
    assert res.success.all()
    np.testing.assert_allclose(res.position_error, 0.0, atol=1e-12)  # [m]
