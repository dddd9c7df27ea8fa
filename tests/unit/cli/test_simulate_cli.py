"""``wirecal simulate`` writes a campaign in the standard file format, with its truth, that
the other commands read as they read measured data; ``wirecal study`` reports achieved vs
predicted errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.io import load_rig, load_robot, read_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import rig_readings


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert err.startswith("error: ")
    return err


def test_noise_free_wire_campaign_reads_back_as_the_true_readings(tmp_path):
    data, truth = tmp_path / "d.csv", tmp_path / "t.yaml"
    code = main(
        [
            "simulate",
            "--rig",
            "paper-3wire",
            "-n",
            "12",
            "--validation",
            "4",
            "--repeats",
            "2",
            "--sigma",
            "0",
            "--seed",
            "3",
            "-o",
            str(data),
            "--truth-out",
            str(truth),
        ]
    )
    assert code == 0
    robot, rig, true_robot = load_robot("se4300"), load_rig("paper-3wire"), load_robot(truth)
    ds = read_measurements(data, robot, rig.wire_names)
    assert ds.n_rows == (12 + 4) * 2
    assert list(ds.split).count("validation") == 8
    # the readings are the rig's readings at the true robot's TCP (independent evaluation)
    expected = rig_readings(rig, tcp_positions(true_robot, ds.q))
    np.testing.assert_allclose(ds.readings, expected, rtol=0, atol=1e-9)  # [m], via mm text
    # the drawn truth is not the nominal robot (default σ: 0.5 mm, 0.05°)
    assert not np.allclose(true_robot.parameter_vector(), robot.parameter_vector())


def test_tracker_campaign_feeds_calibrate(tmp_path, capsys):
    data, truth = tmp_path / "d.csv", tmp_path / "t.yaml"
    assert (
        main(
            [
                "simulate",
                "--tracker",
                "--errors",
                "paper",
                "-n",
                "40",
                "--validation",
                "10",
                "--tracker-sigma",
                "0.01",
                "--seed",
                "1",
                "-o",
                str(data),
                "--truth-out",
                str(truth),
            ]
        )
        == 0
    )
    cal = tmp_path / "cal.yaml"
    # the tracker frame is the truth's base frame: a measured base puts what trades with it
    # (j1.d, j1.theta, d5) into base.*, so the calibrated file compares with the truth directly
    args = ["calibrate", "se4300", str(data), "--model", "position", "--base", "measured"]
    assert main([*args, "-o", str(cal)]) == 0
    q = np.random.default_rng(0).uniform(-0.5, 0.5, (50, 4))
    true_p = tcp_positions(load_robot(truth), q)
    before = np.linalg.norm(tcp_positions(load_robot("se4300"), q) - true_p, axis=1)
    after = np.linalg.norm(tcp_positions(load_robot(cal), q) - true_p, axis=1)
    assert after.mean() < 0.1 * before.mean()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rig", "paper-3wire", "--tracker"], "exactly one instrument"),
        (["--rig", "paper-3wire", "--errors", "length=x"], "--errors: length: expected a number"),
        (["--rig", "paper-3wire", "--errors", "size=1"], "--errors: expected 'length="),
        (["--rig", "paper-3wire", "--sigma", "-1"], "--sigma: expected >= 0 mm (a finite"),
        (["--tracker", "--tracker-pose", "1,2,3"], "--tracker-pose: expected 6 numbers"),
        (["--rig", "no-such-rig"], "no-such-rig"),
    ],
)
def test_bad_simulate_options_exit_2_with_one_line_and_write_nothing(
    tmp_path, capsys, args, message
):
    out = tmp_path / "d.csv"
    assert main(["simulate", *args, "-o", str(out)]) == 2
    assert message in _one_error_line(capsys)
    assert not out.exists()


def test_study_prints_achieved_beside_predicted_and_writes_json(tmp_path, capsys):
    out = tmp_path / "study.json"
    assert main(["study", "--seeds", "3", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "ratio" in text and "S1 3-wire" in text
    rows = json.loads(out.read_text())
    assert {r["model"] for r in rows} == {"point-distance", "distance", "wire"}
    for r in rows:
        assert r["seeds"] == 3 and r["registered_predicted_mm"] > 0


def test_study_needs_at_least_two_seeds(capsys):
    assert main(["study", "--seeds", "1"]) == 2
    assert "--seeds" in _one_error_line(capsys)
