"""Joint error terms through the command line (issue 11 item 3): a nominal robot file that
enables ``error_terms``, data simulated from a true robot file with known scale errors, and
``wirecal calibrate`` recovering them noise-free into the calibrated robot file and the
result JSON, with the dimensionless unit declared (not mm)."""

from __future__ import annotations

import json

import pytest

from wirecal.cli._app import main
from wirecal.io import dump_robot, load_robot

TRUE_SCALES = {"j2": 5e-4, "j3": -3e-4}


def test_calibrate_recovers_scale_errors_from_files(tmp_path, capsys, monkeypatch) -> None:
    ur5 = load_robot("ur5")
    nominal = tmp_path / "nominal.yaml"
    nominal.write_text(dump_robot(ur5.with_terms({j: ["scale"] for j in TRUE_SCALES})))
    truth = tmp_path / "truth.yaml"
    spec = {j: {"scale": {"scale": s}} for j, s in TRUE_SCALES.items()}
    truth.write_text(dump_robot(ur5.with_terms(spec)))
    capsys.readouterr()
    assert main(["show", str(truth)]) == 0
    assert "joint error terms: j2.scale = 0.0005, j3.scale = -0.0003" in capsys.readouterr().out
    data = tmp_path / "data.csv"
    argv = ["simulate", "--robot", str(nominal), "--truth", str(truth), "--tracker"]
    assert main([*argv, "--tracker-sigma", "0", "-n", "40", "--seed", "3", "-o", str(data)]) == 0
    calibrated, result = tmp_path / "cal.yaml", tmp_path / "result.json"
    monkeypatch.setenv("COLUMNS", "200")
    capsys.readouterr()
    argv = ["calibrate", str(nominal), str(data), "-o", str(calibrated), "--json", str(result)]
    assert main(argv) == 0
    table = capsys.readouterr().out
    assert any(line.split("│")[1:3] == [" j2.scale ", " 1    "] for line in table.splitlines())
    terms = dict(load_robot(calibrated).terms)
    for j, s in TRUE_SCALES.items():
        # the CSV carries ~16 digits of mm: 1e-9 of a scale is far above that round-off
        assert terms[f"{j}.scale"] == pytest.approx(s, abs=1e-9)
    params = {p["name"]: p for p in json.loads(result.read_text())["parameters"]}
    assert params["j2.scale"]["unit"] == "1" and params["j2.scale"]["status"] == "identified"
    assert params["j2.scale"]["value"] == pytest.approx(TRUE_SCALES["j2"], abs=1e-9)
    assert params["j2.a"]["unit"] == "mm"
