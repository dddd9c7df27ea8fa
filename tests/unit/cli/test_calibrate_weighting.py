"""``wirecal calibrate --weighting/--sigma/--repeatability``: the demo's generalised least
squares on the command line, with the noise from the flags or the rig file."""

from __future__ import annotations

import json

import pytest
from calibrate_cases import tracker_dataset, wire_dataset, write

from wirecal.cli._app import main


@pytest.fixture(scope="module")
def wires_csv(tmp_path_factory):
    return write(tmp_path_factory.mktemp("w") / "wires.csv", wire_dataset("paper-3wire"))


def _run(capsys, tmp_path, *args):
    out = tmp_path / "r.json"
    code = main(["calibrate", "se4300", *map(str, args), "--json", str(out)])
    captured = capsys.readouterr()
    return code, captured, (json.loads(out.read_text()) if code == 0 else None)


def _j2d(data):
    return next(p for p in data["parameters"] if p["name"] == "j2.d")


def test_the_rig_files_noise_weights_by_default_and_flags_override_it(wires_csv, tmp_path, capsys):
    base = [wires_csv, "--model", "wire", "--rig", "paper-3wire"]
    code, cap, auto = _run(capsys, tmp_path, *base)
    assert code == 0 and "weighting: generalised least squares" in cap.out
    assert auto["weighting"].startswith("generalised least squares")
    code, _, none = _run(capsys, tmp_path, *base, "--weighting", "none")
    assert code == 0 and none["weighting"] == "unweighted least squares (weighting none)"
    # the built-in rig states one linearity for all wires: a uniform σ changes nothing but
    # the stated noise, a σ per wire (here one wire 4× worse) changes the estimate
    code, _, per_wire = _run(capsys, tmp_path, *base, "--sigma", "0.05,0.2,0.05")
    assert code == 0
    assert _j2d(per_wire)["value"] != pytest.approx(_j2d(auto)["value"], rel=1e-6)
    assert _j2d(none)["value"] == pytest.approx(_j2d(auto)["value"], rel=1e-9)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--weighting", "ols"], "--weighting: expected one of auto, gls, none"),
        (["--sigma", "0.05,x"], "--sigma: expected a noise > 0 mm"),
        (["--sigma", "0.05,0.05"], "sigma: expected one value or 3"),
        (["--repeatability", "-1"], "--repeatability: expected a sphere radius >= 0 mm"),
    ],
)
def test_bad_weighting_flags(wires_csv, tmp_path, capsys, args, message):
    code, cap, _ = _run(
        capsys, tmp_path, wires_csv, "--model", "wire", "--rig", "paper-3wire", *args
    )
    assert code == 2 and message in cap.err and cap.err.count("\n") == 1


def test_gls_without_any_noise_is_refused(tmp_path, capsys):
    data = write(tmp_path / "t.csv", tracker_dataset())
    code, cap, _ = _run(capsys, tmp_path, data, "--weighting", "gls")
    assert code == 2 and "need the measurement noise" in cap.err
    # a tracker σ makes the position model's residuals iid with that σ: the χ² test runs
    code, _, res = _run(capsys, tmp_path, data, "--weighting", "gls", "--sigma", "0.015")
    assert code == 0 and res["residuals"]["chi2"]["dof"] > 0


def test_weighting_none_on_measured_points_says_it_was_asked(tmp_path, capsys):
    # found by the review: `--weighting none` printed the iid reason as if GLS had been chosen
    from wirecal.cli._app import main

    data = tmp_path / "t.csv"
    assert main(["simulate", "--robot", "ur5", "--tracker", "-n", "12", "-o", str(data)]) == 0
    capsys.readouterr()
    assert main(["calibrate", "ur5", str(data), "--sigma", "0.015", "--weighting", "none"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "weighting: unweighted least squares (weighting none)" in out
