"""``wirecal plan``: poses file ready to teach, predicted accuracy, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.io import load_rig, load_robot, read_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import rig_readings

FAST = ["--candidates", "300", "--validation", "50"]


def test_plan_writes_measurable_poses_within_limits_and_prints_the_predicted_error(
    tmp_path, capsys
):
    out = tmp_path / "poses.csv"
    rc = main(["plan", "se4300", "--rig", "paper-3wire", "-n", "20", "-o", str(out), *FAST])
    assert rc == 0
    text = capsys.readouterr().out
    assert "predicted validation TCP error" in text and "O1" in text
    assert out.read_text().startswith("# length_unit: mm, angle_unit: deg")
    robot = load_robot("se4300")
    ds = read_measurements(out, robot, require_measurements=False)
    assert ds.q.shape == (20, 4) and np.all(robot.within_limits(ds.q))
    readings = rig_readings(load_rig("paper-3wire"), tcp_positions(robot, ds.q))
    assert np.all(readings <= 5.0)  # [m], the rig's stroke


@pytest.mark.parametrize(
    ("rig", "model", "criterion"),
    [
        ("paper-1d", "point-distance", "sensitivity"),
        (None, "distance", "O3"),
        (None, None, "random"),
    ],
)
def test_plan_runs_every_kind_of_criterion(tmp_path, capsys, rig, model, criterion):
    args = ["plan", "se4300", "-n", "15", "-o", str(tmp_path / "p.csv"), "--criterion", criterion]
    args += (["--rig", rig] if rig else []) + (["--model", model] if model else [])
    assert main(args + FAST) == 0
    assert "poses written to" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--criterion", "O9"], "--criterion: expected one of O1"),
        (["--model", "laser"], "--model: expected one of position"),
        (["-n", "1"], "-n: expected >= 2, got 1"),
        (["-n", "1000000000"], "-n: expected <= 10,000, got 1,000,000,000"),
        (["--seed", "-1"], "--seed: expected an integer >= 0"),
        (["--validation", "0"], "--validation: expected >= 1, got 0"),
        (["--sigma", "nan"], "--sigma: expected > 0 mm (a finite number), got nan"),
        (["--model", "wire"], "--model wire needs a wire rig"),
        (["--criterion", "sensitivity"], "--criterion sensitivity needs a wire rig"),
        (["--candidates", "10"], "--candidates: expected >= -n"),
        (["--sigma", "-1"], "--sigma: expected > 0 mm"),
    ],
)
def test_plan_rejects_bad_input_with_one_line_and_exit_2(tmp_path, capsys, extra, message):
    out = tmp_path / "p.csv"
    rc = main(["plan", "se4300", "-o", str(out), *FAST, *extra])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and message in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_plan_refuses_an_output_folder_that_does_not_exist(tmp_path, capsys):
    rc = main(["plan", "se4300", "-o", str(tmp_path / "nope" / "p.csv"), *FAST])
    err = capsys.readouterr().err
    assert rc == 2 and "does not exist" in err and len(err.strip().splitlines()) == 1
