"""Commands that need a wire rig refuse another measurement system given as ``--rig`` (the
built-in ball-bar: one distance reading, no pulleys) with one line naming what they need,
exit 2, before any work and without writing a file."""

from __future__ import annotations

import pytest

from wirecal.cli._app import main

BALLBAR = "'ballbar' (ballbar) has one reading"


def _refusal(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


def test_locate_with_a_ballbar_names_the_3_wires_it_needs(tmp_path, capsys):
    data = tmp_path / "bar.csv"
    data.write_text("# length_unit: mm\nq1,q2,q3,q4,bar\n0,0,0,0,1000\n", encoding="utf-8")
    out = tmp_path / "points.csv"
    assert main(["locate", "ballbar", str(data), "-o", str(out)]) == 2
    assert _refusal(capsys) == f"error: locate needs a wire rig of 3+ wires; {BALLBAR}"
    assert not out.exists()


def test_locate_keeps_its_message_for_a_rig_of_too_few_wires(tmp_path, capsys):
    data = tmp_path / "w.csv"
    data.write_text("# length_unit: mm\nq1,q2,q3,q4,w1\n0,0,0,0,1000\n", encoding="utf-8")
    assert main(["locate", "paper-1d", str(data), "-o", str(tmp_path / "p.csv")]) == 2
    assert _refusal(capsys) == "error: rig 'paper-1d' has 1 wire(s); locate needs at least 3"


def test_plan_by_sensitivity_with_a_ballbar_is_refused(tmp_path, capsys):
    out = tmp_path / "poses.csv"
    argv = ["plan", "se4300", "--rig", "ballbar", "--criterion", "sensitivity", "-n", "20"]
    assert main([*argv, "-o", str(out)]) == 2
    assert _refusal(capsys) == f"error: plan --criterion sensitivity needs a wire rig; {BALLBAR}"
    assert not out.exists()


def test_sensitivity_map_of_a_ballbar_is_refused(tmp_path, capsys):
    out = tmp_path / "map.csv"
    assert main(["sensitivity", "--rig", "ballbar", "--csv", str(out)]) == 2
    assert _refusal(capsys) == f"error: sensitivity needs a wire rig; {BALLBAR}"
    assert not out.exists()


@pytest.mark.parametrize("criterion", ["O1", "random"])
def test_plan_with_a_ballbar_still_plans_by_other_criteria(tmp_path, criterion):
    # any measurement system filters the candidates and builds the design: no refusal
    out = tmp_path / "poses.csv"
    argv = ["plan", "se4300", "--rig", "ballbar", "--criterion", criterion, "-n", "30"]
    assert main([*argv, "--candidates", "200", "--seed", "1", "-o", str(out)]) == 0
    lines = [ln for ln in out.read_text(encoding="utf-8").splitlines() if not ln.startswith("#")]
    assert len(lines) == 1 + 30  # header and the chosen poses
