"""Issue 5, "must show": after calibration the validation error of the 3-wire and the
multiplexed systems reaches the statistical limit predicted from the identified covariance
(within 15 %), at the stated noise: σ = 0.05 mm per reading, 1 mm repeatability sphere,
5 readings averaged, the paper's 50 calibration points."""

from __future__ import annotations

import pytest

from wirecal.io import load_robot
from wirecal.simulation import PAPER_SYSTEMS, paper_scenario, study


@pytest.fixture(scope="module")
def rows():
    scn = paper_scenario(load_robot("se4300"))
    systems = [s for s in PAPER_SYSTEMS if s[1] != "paper-1d"]
    return {(r.system, r.model): r for r in study(scn, range(2000, 2060), systems)}


@pytest.mark.parametrize(
    ("system", "model"),
    [
        ("S1 3-wire", "wire"),
        ("S1 3-wire", "distance"),
        ("S3 multiplexed", "wire"),
        ("S3 multiplexed", "distance"),
    ],
)
def test_validation_error_reaches_the_predicted_limit(rows, system, model):
    s = rows[(system, model)].summary()
    print(system, model, s)
    assert s["failures"] == 0
    # RMS over 60 seeds of the registered validation error vs the prediction
    assert s["registered_ratio"] == pytest.approx(1.0, abs=0.15)


def test_wire_model_beats_the_papers_distance_model_on_the_multiplexed_system(rows):
    wire = rows[("S3 multiplexed", "wire")].summary()
    dist = rows[("S3 multiplexed", "distance")].summary()
    assert wire["registered_achieved_mean_mm"] < dist["registered_achieved_mean_mm"]
