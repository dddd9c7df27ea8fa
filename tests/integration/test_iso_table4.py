"""The paper's Table 4 layout on simulated data (examples/table4_simulated.py).

Five ISO 9283 poses × 30 cycles, robot repeatability a 0.5 mm sphere, tracker σ = 15 µm;
three rows: before (nominal inverse kinematics), after a tracker calibration (``position``
model), after a multiplexed-wire calibration (``wire`` model). The checks compare the
statistics with values derived independently of the ISO / statistics code:

* AP_P of every pose equals the static error of the true robot at the commanded axes,
  |FK_true(q) − target|, up to the mean of 30 repeatability draws (per coordinate
  ρ/√5/√30 = 0.041 mm; 0.2 mm is > 4σ of the 3-D deviation);
* RP of a uniform ball of radius ρ: l = distance of a uniform point from the centre has
  E l = 3ρ/4 and Var l = 3ρ²/5 − 9ρ²/16 = 3ρ²/80, so RP = l̄ + 3 S_l ≈ (0.75 + 3·0.1936) ρ
  = 1.331 ρ (±25 %: 30 cycles give RP a sampling std of ≈ 0.08 ρ);
* the RMS of a row's 150 errors is sqrt(mean static² + 3ρ²/5 + 3σ²) (repeatability and
  tracker noise independent of the static error) within 10 % (E r² of the ball is 3ρ²/5,
  relative sampling std of its mean over 150 draws 3.6 %);
* each calibrated model's static error at P1 … P5 is within 4 × its predicted error.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from wirecal.cli._app import main

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "table4_simulated.py"
RHO = 0.5e-3  # m, the script's repeatability sphere
SIGMA = 15e-6  # m, the script's tracker noise


def _load_script():
    spec = importlib.util.spec_from_file_location("table4_simulated", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    out = tmp_path_factory.mktemp("table4")
    module = _load_script()
    assert module.REPEATABILITY == RHO and module.TRACKER_SIGMA == SIGMA
    return module.table4(seed=0, out=out), out


def test_the_table_has_the_papers_three_rows_of_five_poses_times_thirty_cycles(table):
    t, _ = table
    assert list(t["rows"]) == [
        "before (nominal)",
        "after, laser tracker",
        "after, multiplexed wire",
    ]
    for row in t["rows"].values():
        assert row["stats"].n == 150
        assert row["ap_p"].shape == (5,) and row["rp"].shape == (5,)
        np.testing.assert_array_equal(np.bincount(row["pose"]), np.full(5, 30))


def test_pose_accuracy_equals_the_static_error_of_the_true_robot(table):
    t, _ = table
    for label, row in t["rows"].items():
        np.testing.assert_allclose(
            row["ap_p"], row["true_static_error"], atol=0.2e-3, err_msg=label
        )


def test_pose_repeatability_is_that_of_the_repeatability_sphere(table):
    t, _ = table
    expected = (0.75 + 3 * np.sqrt(3 / 80)) * RHO
    for label, row in t["rows"].items():
        np.testing.assert_allclose(row["rp"], expected, rtol=0.25, err_msg=label)


def test_row_rms_combines_static_error_repeatability_and_tracker_noise(table):
    t, _ = table
    for label, row in t["rows"].items():
        static = row["true_static_error"]
        expected = np.sqrt(np.mean(static**2) + 3 * RHO**2 / 5 + 3 * SIGMA**2)
        np.testing.assert_allclose(row["stats"].rms, expected, rtol=0.10, err_msg=label)


def test_calibration_brings_the_error_down_to_the_predicted_level(table):
    t, _ = table
    rows = t["rows"]
    before = rows["before (nominal)"]
    tracker = rows["after, laser tracker"]
    wire = rows["after, multiplexed wire"]
    # the geometric error of the Table 2 truth: several mm before
    assert before["true_static_error"].mean() > 2e-3
    assert before["stats"].mean > 5 * tracker["stats"].mean
    for row in (tracker, wire):
        assert np.all(row["true_static_error"] <= 4 * row["predicted"])
    # the ±0.5 mm wire encoder predicts a much larger model error than the 15 µm tracker
    assert np.sqrt(np.mean(wire["predicted"] ** 2)) > 3 * np.sqrt(
        np.mean(tracker["predicted"] ** 2)
    )


@pytest.mark.parametrize("name", ["nominal", "tracker", "wire"])
def test_wirecal_evaluate_reproduces_each_row_from_the_written_files(table, name, capsys):
    # The files the script writes with --out, evaluated with the model that produced the
    # axis values: commanded = FK_model(q) = the target, so the statistics are the row's.
    t, out = table
    label = {
        "nominal": "before (nominal)",
        "tracker": "after, laser tracker",
        "wire": "after, multiplexed wire",
    }[name]
    robot = "se4300" if name == "nominal" else str(out / f"{name}.yaml")
    result = out / f"{name}.json"
    rc = main(["evaluate", robot, str(out / f"run_{name}.csv"), "--json", str(result)])
    assert rc == 0, capsys.readouterr().err
    data = json.loads(result.read_text())
    row = t["rows"][label]
    stats = data["validation"]["stats"]["position_before"]
    np.testing.assert_allclose(
        [stats["max_mm"], stats["mean_mm"], stats["std_mm"]],
        np.array([row["stats"].max, row["stats"].mean, row["stats"].std]) * 1e3,
        atol=1e-6,
    )  # mm
    np.testing.assert_allclose(data["iso9283"]["rp_mm"], row["rp"] * 1e3, atol=1e-6)  # mm
