"""Issue 13.8: chains a user builds with ``simulate``. ``--poses`` keeps the file's point
ids (the ISO cube's P1 … P5 × cycles stay grouped, so ``evaluate`` reports RP per pose) and
``--validation`` adds validation poses to it; bad numbers are one-line errors (exit 2)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.io import load_robot, read_measurements

ROBOT = load_robot("se4300")


@pytest.fixture(scope="module")
def cube_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("cube") / "cube.csv"
    assert main(["cube", "se4300", "-o", str(path), "--cycles", "30"]) == 0
    return path


def _simulate(cube_csv, out, *extra):
    argv = ["simulate", "--tracker", "--poses", str(cube_csv), "--tracker-sigma", "0"]
    argv += ["--errors", "length=0,angle=0", "--repeatability", "0.2", "-o", str(out), *extra]
    assert main(argv) == 0


def test_poses_file_point_ids_are_kept_row_by_row(cube_csv, tmp_path):
    out = tmp_path / "d.csv"
    _simulate(cube_csv, out)
    program = read_measurements(cube_csv, ROBOT, require_measurements=False)
    sim = read_measurements(out, ROBOT)
    assert sim.point_ids.tolist() == program.point_ids.tolist()  # P1 … P5, 30 times
    np.testing.assert_allclose(sim.q, program.q, atol=1e-12)
    # each row is its own visit: the 30 cycles of P1 scatter inside the 0.2 mm sphere
    p1 = sim.points[sim.point_ids == "P1"]
    spread = np.linalg.norm(p1 - p1.mean(axis=0), axis=1)
    assert len(p1) == 30 and 0 < spread.max() < 0.4e-3  # m


def test_evaluate_reports_repeatability_per_cube_pose(cube_csv, tmp_path, capsys, monkeypatch):
    out = tmp_path / "d.csv"
    _simulate(cube_csv, out)
    capsys.readouterr()
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["evaluate", "se4300", str(out)]) == 0
    text = capsys.readouterr().out
    # uniform points in a ball of radius ρ: E|x| = 3ρ/4, Var|x| = 3ρ²/5 − (3ρ/4)², so
    # RP = l̄ + 3 S_l ≈ 0.150 + 3 × 0.0387 = 0.266 mm for ρ = 0.2 mm (30 cycles: ± ~0.04)
    for pose in ("P1", "P2", "P3", "P4", "P5"):
        row = next(line for line in text.splitlines() if re.search(rf"\b{pose}\b", line))
        rp = float(re.findall(r"\d+\.\d+", row)[-1])
        assert 0.2 < rp < 0.34, row


def test_validation_poses_are_added_to_a_poses_file(cube_csv, tmp_path):
    out = tmp_path / "d.csv"
    _simulate(cube_csv, out, "--validation", "4")
    sim = read_measurements(out, ROBOT)
    val = sim.split == "validation"
    assert int(val.sum()) == 4
    assert sim.point_ids[val].tolist() == ["V1", "V2", "V3", "V4"]
    assert int((sim.split == "calibration").sum()) == 150


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "--seed: expected an integer >= 0 (a random seed), got -1"),
        (["-n", str(10**9)], "-n: expected <= 1,000,000, got 1,000,000,000"),
        (["-n", "0"], "-n: expected >= 1, got 0"),
        (["--validation", "-2"], "--validation: expected >= 0, got -2"),
        (["--repeats", "100000"], "--repeats: expected <= 1,000, got 100,000"),
        (["-n", "500000", "--repeats", "20"], "at most 5,000,000 are simulated"),
        (
            ["--tracker-pose", "nan,0,0,0,0,0"],
            "--tracker-pose: expected 6 finite numbers x,y,z,rx,ry,rz (mm, deg)",
        ),
        (["--tracker-sigma", "nan"], "--tracker-sigma: expected >= 0 mm (a finite number)"),
        (["--repeatability", "inf"], "--repeatability: expected >= 0 mm (a finite number)"),
        (["--errors", "length=inf"], "--errors: length: expected a finite σ >= 0"),
        (["--rig-truth-out", "r.yaml"], "--rig-truth-out needs a wire rig (--rig)"),
    ],
)
def test_bad_numbers_are_one_line_errors(args, message, tmp_path, capsys):
    out = tmp_path / "d.csv"
    assert main(["simulate", "--tracker", "-o", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["cube", "se4300", "--seed", "-3"], "--seed: expected an integer >= 0"),
        (["cube", "se4300", "--cycles", str(10**9)], "--cycles: expected <= 100,000"),
        (["sensitivity", "--samples", "-1"], "--samples: expected >= 1"),
        (["sensitivity", "--radius", "nan"], "--radius: expected > 0 mm (a finite number)"),
        (["study", "--seeds", str(10**9)], "--seeds: expected <= 10,000"),
        (["study", "--first-seed", "-1"], "--first-seed: expected an integer >= 0"),
        (["study", "--sigma", "nan"], "--sigma: expected >= 0 mm (a finite number)"),
        (["plan", "se4300", "--candidates", str(10**9)], "--candidates: expected <= 200,000"),
    ],
)
def test_other_commands_check_their_numbers_too(argv, message, tmp_path, capsys):
    out = tmp_path / "o.csv"
    full = [*argv, "-o", str(out)] if argv[0] in ("cube", "plan") else argv
    assert main(full) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_simulated_readings_stay_inside_the_sensor_range_so_the_reader_takes_them(tmp_path):
    # with margin 0 on the nominal robot, 45 of 200 000 simulated rows (se4300, paper-3wire,
    # seed 1) read past the 5000 mm stroke — line 14898, w3 = 5000.91 mm — and the reader
    # refused wirecal's own file; the candidates now keep 20 mm from both ends of the range
    from wirecal.cli import main
    from wirecal.io import load_rig, load_robot, read_measurements

    out = tmp_path / "big.csv"
    args = ["simulate", "--robot", "se4300", "--rig", "paper-3wire", "-n", "15000"]
    assert main([*args, "--seed", "1", "-o", str(out)]) == 0
    ds = read_measurements(out, load_robot("se4300"), load_rig("paper-3wire"))
    assert ds.n_rows == 15000
    assert float(np.nanmax(ds.readings)) < 5.0 - 0.015  # [m]
