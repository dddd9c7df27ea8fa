"""``wirecal calibrate --model distance-all`` without the pair list (issue 17.3): the summary
line, the JSON and the report say how the per-pair residuals are summarised when the list
is not formed (above 1,000 poses; the limit lowered here), and look as before when it is."""

from __future__ import annotations

import json

import pytest
from calibrate_cases import tracker_dataset, write

from wirecal.cli._app import main
from wirecal.identification import _outliers, _result
from wirecal.report._parameters import residual_section


@pytest.fixture(scope="module")
def tracker_csv(tmp_path_factory):
    return write(tmp_path_factory.mktemp("tracker") / "tracker.csv", tracker_dataset(n_cal=60))


def _calibrate(tmp_path, csv, capsys):
    res = tmp_path / "res.json"
    args = ["calibrate", "se4300", str(csv), "--model", "distance-all", "--sigma", "0.02"]
    code = main([*args, "-o", str(tmp_path / "cal.yaml"), "--json", str(res)])
    out = " ".join(capsys.readouterr().out.split())
    assert code == 0, out
    return out, json.loads(res.read_text())


def test_large_run_summarises_the_pairs(tmp_path, tracker_csv, capsys, monkeypatch):
    for mod in (_result, _outliers):
        monkeypatch.setattr(mod, "DENSE_PAIRS", 100)
    out, data = _calibrate(tmp_path, tracker_csv, capsys)
    res = data["residuals"]
    n_pairs = data["n_poses"] * (data["n_poses"] - 1) // 2
    assert data["n_residuals"] == res["n_pairs"] == n_pairs
    assert "after_mm" not in res  # the list is not formed
    note = res["pairs_note"]
    assert f"all {n_pairs:,} pair residuals" in note and "not listed" in note
    worst = res["worst_pairs"]
    assert len(worst) == 10 and all(len(w["poses"]) == 2 for w in worst)
    assert abs(worst[0]["residual_mm"]) == pytest.approx(res["after_max_mm"], rel=1e-12)
    assert len(res["per_pose_pairs_rms_mm"]) == data["n_poses"]
    line = worst[0]["poses"]
    assert f"{n_pairs:,} pair residuals summarised" in out
    assert f"file lines {line[0]} and {line[1]}" in out
    html = residual_section(data, "res.json")  # the report's residual section of this file
    assert "not listed" in html and "file line of pose i" in html  # numbered by file line
    assert f"<td>{line[0]}</td><td>{line[1]}</td>" in html


def test_small_run_lists_the_pairs_as_before(tmp_path, tracker_csv, capsys):
    out, data = _calibrate(tmp_path, tracker_csv, capsys)
    res = data["residuals"]
    n_pairs = data["n_poses"] * (data["n_poses"] - 1) // 2
    assert len(res["after_mm"]) == n_pairs
    assert max(abs(v) for v in res["after_mm"]) == pytest.approx(res["after_max_mm"], rel=1e-12)
    assert "listed in after_mm" in res["pairs_note"]
    assert "pair residuals summarised" not in out
