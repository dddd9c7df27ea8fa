"""Compensation against a known truth: ISO-cube targets compensated with a calibrated model
reach the TRUE robot within the calibration's predicted error; the nominal model misses by
the uncalibrated error.

Set-up: the nominal SE4300 and the paper's Table 2 true robot; the 50 low-sensitivity
calibration poses of the paper scenario (seed 0); targets P1 … P5 of the nominal model's
ISO 9283 cube. Two calibrations, each repeated over 40 noise seeds:

* laser tracker, σ = 50 µm per coordinate, registered to the base (``position`` model with
  the tracker frame fixed);
* 3-wire rig (S1), σ = 50 µm per reading, 5 readings averaged, ``wire`` model with the rig
  placement and offsets identified, except rig.z and rig.rz: they enter only with the
  robot's j1.d and j1.theta, whose side is then identified — the rig, placed as given (the
  true placement), defines the base height and azimuth, which compensation in the base frame
  needs. (Free, they would take the robot's errors of d1, θ1, d5 into the rig instead.)

The predicted error at a pose is ``result.predicted_tcp_error(q)`` = sqrt(tr(J_p C J_pᵀ)),
the RMS of the 3-D position error implied by the parameter covariance. Criteria:

* the Monte-Carlo RMS of the true error at each target lies within 0.75 … 1.3 × the mean
  predicted RMS (40 seeds: the sampling error of an RMS over 40 draws is ≈ 11 %);
* every seed and target: |error| ≤ 4 × predicted;
* the nominal solution misses by the uncalibrated error: > 0.5 mm at every target and
  > 2 mm on average, 50 × more than the compensated solution.
"""

from __future__ import annotations

import numpy as np
import pytest

from wirecal.evaluation import compensate, iso_cube
from wirecal.identification import build_model, calibrate
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions
from wirecal.measurement import WireNoise
from wirecal.simulation import (
    paper_scenario,
    simulate_tracker_data,
    simulate_wire_data,
)

N_SEEDS = 40
SIGMA = 50e-6  # m


@pytest.fixture(scope="module")
def setup():
    nominal = load_robot("se4300")
    scn = paper_scenario(nominal, seed=0)
    cube = iso_cube(nominal, rng=np.random.default_rng(2))
    return nominal, scn, cube.positions


def _tracker(nominal, scn, seed):
    data = simulate_tracker_data(
        scn.truth, scn.q_cal, sigma=SIGMA, rng=np.random.default_rng(100 + seed)
    )
    model = build_model("position", nominal, data.q, points=data.points)
    return calibrate(model, fix=["rig.*"])


def _wire(nominal, scn, seed):
    rig = scn.rigs["paper-3wire"]
    data = simulate_wire_data(
        scn.truth,
        rig,
        scn.q_cal,
        noise=WireNoise(sigma=SIGMA),
        repeats=5,
        rng=np.random.default_rng(200 + seed),
    )
    avg = data.averaged()
    q, readings = avg.q, avg.readings
    return calibrate(
        build_model("wire", nominal, q, readings=readings, rig=rig), fix=["rig.z", "rig.rz"]
    )


@pytest.mark.parametrize("calibration", [_tracker, _wire], ids=["tracker", "3-wire"])
def test_compensated_targets_reach_the_true_robot_within_the_predicted_error(setup, calibration):
    nominal, scn, targets = setup
    errors, predicted = [], []
    for seed in range(N_SEEDS):
        result = calibration(nominal, scn, seed)
        comp = compensate(nominal, result.robot, targets)
        assert np.all(comp.status == "ok")
        # the calibrated model itself reaches the targets (IK converged)
        np.testing.assert_allclose(tcp_positions(result.robot, comp.q), targets, atol=1e-9)  # m
        errors.append(np.linalg.norm(tcp_positions(scn.truth, comp.q) - targets, axis=1))
        predicted.append(result.predicted_tcp_error(comp.q))
    errors, predicted = np.array(errors), np.array(predicted)  # (n_seeds, 5) [m]
    mc_rms = np.sqrt(np.mean(errors**2, axis=0))
    pred_rms = np.sqrt(np.mean(predicted**2, axis=0))
    ratio = mc_rms / pred_rms
    assert np.all((ratio > 0.75) & (ratio < 1.3)), ratio
    assert np.all(errors <= 4 * predicted), (errors / predicted).max()
    # Order of magnitude stated in docs/validation.md: some 20–50 µm with σ = 50 µm.
    assert pred_rms.max() < 0.1e-3

    # The nominal solution on the true robot: the uncalibrated error.
    q_nominal = compensate(nominal, nominal, targets).q
    miss = np.linalg.norm(tcp_positions(scn.truth, q_nominal) - targets, axis=1)
    assert miss.min() > 0.5e-3 and miss.mean() > 2e-3, miss
    assert miss.mean() > 50 * mc_rms.mean()


def test_the_nominal_start_equals_the_closed_form_and_the_correction_is_small(setup):
    # The corrected axes start from the closed-form nominal solution and move by no more
    # than the calibration changed the model (a few mm at ~2 m reach: < 0.5°).
    nominal, scn, targets = setup
    comp = compensate(nominal, scn.truth, targets)
    np.testing.assert_allclose(
        tcp_positions(nominal, comp.q_start), targets, atol=1e-9
    )  # m: the start is the nominal solution
    assert np.abs(np.degrees(comp.q - comp.q_start)).max() < 0.5
    # filtered target = nominal FK of the corrected axes: the Cartesian shift is the
    # opposite of the true error of the nominal solution, to first order
    miss = tcp_positions(scn.truth, comp.q_start) - targets
    np.testing.assert_allclose(comp.shift, -miss, atol=0.05e-3)  # m
