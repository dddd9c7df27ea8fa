"""``wirecal sensitivity``: the map's CSV and figure, runtime and the three findings."""

from __future__ import annotations

import csv

from wirecal.cli._app import main


def test_sensitivity_writes_the_map_and_the_figure_and_prints_the_findings(tmp_path, capsys):
    png, table = tmp_path / "s.png", tmp_path / "s.csv"
    rc = main(["sensitivity", "-o", str(png), "--csv", str(table)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "10701 configurations × 10 samples in a 10 mm sphere" in out
    assert "computed in" in out
    assert "finding 1, minimum at β = 0: yes" in out
    assert "finding 2, S decreases with l" in out and "finding 3, S decreases with z" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = table.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# length_unit: mm, angle_unit: deg")
    rows = list(csv.DictReader(lines[1:]))
    assert len(rows) == 10701
    assert {float(r["section_deg"]) for r in rows} == set(range(-160, 161, 40))
    first = rows[0]
    assert float(first["q1_deg"]) == -160.0 and float(first["q2_deg"]) == -45.0


def test_sensitivity_rejects_bad_options_with_one_line(tmp_path, capsys):
    assert main(["sensitivity", "--radius", "0"]) == 2
    err = capsys.readouterr().err
    assert "--radius: expected > 0 mm" in err and len(err.strip().splitlines()) == 1
    assert main(["sensitivity", "--samples", "0"]) == 2
    assert "--samples: expected >= 1" in capsys.readouterr().err
    assert main(["sensitivity", "--csv", str(tmp_path / "no" / "s.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["sensitivity", "--rig", "no-such-rig"]) == 2
    assert "no such rig file" in capsys.readouterr().err
