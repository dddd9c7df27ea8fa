"""User mistakes in the identification API end in one clear DataError, not in a scipy or
numpy traceback or a silent NaN."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.identification import DistanceModel, PositionModel, WireModel, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.measurement import rig_readings
from wirecal.simulation import paper_rigs


@pytest.fixture(scope="module")
def case():
    robot = load_robot("se4300")
    q = np.random.default_rng(0).uniform(-0.5, 0.5, (20, 4))
    return robot, q, tcp_positions(robot, q)


@pytest.mark.parametrize("lower_j1a", ["equal", "nan"])
def test_bounds_that_are_empty_or_nan_are_refused(case, lower_j1a):
    robot, q, p = case
    model = PositionModel.build(robot, q, p)
    lo = model.x0 - 1.0
    hi = model.x0 + 1.0
    lo[0] = hi[0] if lower_j1a == "equal" else np.nan
    with pytest.raises(DataError, match=r"bounds: j1\.a needs lower < upper"):
        calibrate(model, bounds=(lo, hi))


def test_point_covariance_must_be_positive_definite(case):
    robot, q, p = case
    covs = np.tile(-np.eye(3) * 1e-8, (len(q), 1, 1))
    with pytest.raises(DataError, match="pose 1 is not positive definite"):
        DistanceModel.build(robot, q, p, point_covariance=covs)


def test_reading_sigma_needs_one_value_per_wire(case):
    robot, q, _ = case
    rig = paper_rigs()["paper-3wire"]
    readings = rig_readings(rig, tcp_positions(robot, q))
    with pytest.raises(DataError, match="reading_sigma: expected one value or 3"):
        WireModel.build(robot, q, readings, rig, reading_sigma=[1e-4, 1e-4])
    with pytest.raises(DataError, match="point_variance: expected a number"):
        WireModel.build(robot, q, readings, rig, reading_sigma=1e-4, point_variance=None)
