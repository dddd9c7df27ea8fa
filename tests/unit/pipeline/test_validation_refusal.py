"""A calibrated robot that is worse than the nominal one on the validation rows is not
written (found by the review: one row with x 50 mm off, linear loss, exit 0 and "every
change within its tolerance" while the validation error grew 3.1 -> 4.1 mm)."""

from __future__ import annotations

from wirecal.cli._app import main
from wirecal.pipeline._run import _validation_worse


def _campaign(tmp_path, capsys):
    data = tmp_path / "ur5.csv"
    args = ["simulate", "--robot", "ur5", "--tracker", "-n", "40", "--validation", "10"]
    assert main([*args, "--seed", "3", "-o", str(data)]) == 0
    capsys.readouterr()
    return data


def _with_gross_error(data, out, mm):
    lines = data.read_text().splitlines()
    k = lines[1].split(",").index("x")
    cells = lines[5].split(",")  # a calibration row (the validation rows come last)
    cells[k] = repr(float(cells[k]) + mm)
    lines[5] = ",".join(cells)
    out.write_text("\n".join(lines) + "\n")
    return out


def test_a_calibration_worse_on_validation_is_refused_and_force_writes_it(tmp_path, capsys):
    data = _campaign(tmp_path, capsys)
    bad = _with_gross_error(data, tmp_path / "gross.csv", 50.0)
    cal = tmp_path / "cal.yaml"
    base = ["calibrate", "ur5", str(bad), "--model", "position", "--sigma", "0.015"]
    assert main([*base, "-o", str(cal)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "validation poses the position error grew" in err, err
    assert not cal.exists()
    # the robust loss finds the row: the result improves and is written
    assert main([*base, "--loss", "soft_l1", "-o", str(cal)]) == 0
    assert cal.exists()
    capsys.readouterr()
    # the clean file calibrates as before
    assert main(["calibrate", "ur5", str(data), "--sigma", "0.015", "-o", str(cal)]) == 0


def test_the_rule_by_hand():
    assert _validation_worse(None) == ""
    block = {"quantity": "position error", "per_pose_before_m": [0.002, 0.002]}
    assert _validation_worse({**block, "per_pose_after_m": [0.0021, 0.0020]}) == ""  # < 5 %
    text = _validation_worse({**block, "per_pose_after_m": [0.003, 0.003]})
    assert "RMS 2 -> 3 mm" in text
    # at the noise floor of a perfect model nothing is refused
    assert (
        _validation_worse({**block, "per_pose_before_m": [0, 0], "per_pose_after_m": [5e-7, 0]})
        == ""
    )
