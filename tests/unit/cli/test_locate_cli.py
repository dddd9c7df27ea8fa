"""``wirecal locate RIG DATA.csv -o POINTS.csv``: known points through the CLI, bad input."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.measurement import rig_3wire, rig_multiplexed, rig_readings

PLACEMENT = (1.6, 0.0, -1.3, 0.0, 0.0, 0.0)
POINTS = np.array([[1.2, 0.1, 0.2], [2.0, -0.6, 0.9], [0.9, 0.7, -0.5]])  # base frame [m]


def _write(path, header, rows):
    lines = ["# length_unit: mm, angle_unit: deg", ",".join(header)]
    lines += [",".join("" if v is None else str(v) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _read(path):
    with path.open(encoding="utf-8") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _xyz(rows):
    return np.array([[float(r[c]) for c in "xyz"] for r in rows]) * 1e-3


@pytest.fixture
def three_wire_csv(tmp_path):
    rig = rig_3wire(1.0, 0.015, rig2base=PLACEMENT)
    readings_mm = rig_readings(rig, POINTS) * 1e3
    path = tmp_path / "data.csv"
    _write(
        path,
        ["q1", "q2", "w1", "w2", "w3"],
        [[10 * i, -5, *map(repr, r)] for i, r in enumerate(readings_mm.tolist())],
    )
    return path


def test_locate_writes_known_points_in_the_rig_frame(three_wire_csv, tmp_path, capsys):
    out = tmp_path / "points.csv"
    assert main(["locate", "paper-3wire", str(three_wire_csv), "-o", str(out)]) == 0
    rows = _read(out)
    np.testing.assert_allclose(_xyz(rows), POINTS - np.array(PLACEMENT[:3]), atol=1e-9)  # m
    assert [r["status"] for r in rows] == ["ok"] * 3
    assert [r["q1"] for r in rows] == ["0.0", "10.0", "20.0"]
    assert max(float(r["residual"]) for r in rows) < 1e-6  # mm
    assert "located 3 of 3 points" in capsys.readouterr().out


def test_locate_can_write_base_frame_points(three_wire_csv, tmp_path):
    out = tmp_path / "points.csv"
    args = ["locate", "paper-3wire", str(three_wire_csv), "-o", str(out), "--frame", "base"]
    assert main(args) == 0
    np.testing.assert_allclose(_xyz(_read(out)), POINTS, atol=1e-9)  # m


def test_multiplexed_routings_on_separate_rows_are_merged_by_point_id(tmp_path, capsys):
    rig = rig_multiplexed(0.6, 0.015, rig2base=PLACEMENT)
    readings_mm = rig_readings(rig, POINTS) * 1e3
    rows = []
    for i, r in enumerate(readings_mm.tolist()):
        for k in range(3):  # one routing per visit of the pose
            cells = [None, None, None]
            cells[k] = repr(r[k])
            rows.append([0, *cells, f"p{i}"])
    rows.append([0, repr(float(readings_mm[0, 0])), None, None, "lonely"])
    data = tmp_path / "mux.csv"
    _write(data, ["q1", "w1", "w12", "w13", "point"], rows)
    out = tmp_path / "points.csv"
    assert main(["locate", "paper-multiplexed", str(data), "-o", str(out), "--frame", "base"]) == 0
    got = _read(out)
    assert [r["point"] for r in got] == ["p0", "p1", "p2", "lonely"]
    assert [r["status"] for r in got] == ["ok", "ok", "ok", "too_few_readings"]
    assert got[3]["x"] == ""
    np.testing.assert_allclose(_xyz(got[:3]), POINTS, atol=1e-9)  # m
    assert "1 point(s) too few readings" in capsys.readouterr().out


def test_negative_reading_exits_2_with_one_line_naming_row_and_wire(tmp_path, capsys):
    data = tmp_path / "bad.csv"
    _write(data, ["q1", "w1", "w2", "w3"], [[0, 2000, 2100, 2200], [0, 2000, -5, 2200]])
    out = tmp_path / "points.csv"
    assert main(["locate", "paper-3wire", str(data), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0  # line 1 comment, line 2 header: the bad row is line 4
    assert (
        err.startswith("error: ")
        and "line 4, column 'w2': wire reading -5 mm is negative" in err
        and "bad.csv" in err
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["paper-1d"], r"rig 'paper-1d' has 1 wire\(s\); locate needs at least 3"),
        (["paper-9wire"], r"no built-in rig of that name"),
        (["paper-3wire", "--frame", "world"], r"--frame: expected 'rig' or 'base'"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(three_wire_csv, tmp_path, capsys, args, message):
    out = tmp_path / "points.csv"
    rig, *rest = args
    assert main(["locate", rig, str(three_wire_csv), "-o", str(out), *rest]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert re.search(message, err)
    assert not out.exists()


def test_missing_output_folder_and_missing_data_exit_2(three_wire_csv, tmp_path, capsys):
    assert (
        main(["locate", "paper-3wire", str(three_wire_csv), "-o", str(tmp_path / "no/p.csv")]) == 2
    )
    assert "does not exist" in capsys.readouterr().err
    assert (
        main(["locate", "paper-3wire", str(tmp_path / "none.csv"), "-o", str(tmp_path / "p.csv")])
        == 2
    )
    assert "not found" in capsys.readouterr().err


def test_rows_not_located_say_why_in_the_reason_column_and_the_summary(tmp_path, capsys):
    rig = rig_3wire(1.0, 0.015, rig2base=PLACEMENT)
    readings_mm = rig_readings(rig, POINTS) * 1e3
    rows = [[10 * i, -5, *map(repr, r)] for i, r in enumerate(readings_mm.tolist())]
    rows[1][3] = None  # point 1: wire w2 not read
    path = tmp_path / "data.csv"
    _write(path, ["q1", "q2", "w1", "w2", "w3"], rows)
    out = tmp_path / "points.csv"
    assert main(["locate", "paper-3wire", str(path), "-o", str(out)]) == 0
    got = _read(out)
    assert [r["status"] for r in got] == ["ok", "too_few_readings", "ok"]
    assert [r["reason"] for r in got] == [
        "",
        "2 reading(s); at least 3 are needed to locate a point",
        "",
    ]
    assert got[1]["x"] == ""
    text = capsys.readouterr().out
    assert "located 2 of 3 points" in text
    assert "point 1 (line 4): 2 reading(s); at least 3 are needed" in text


def test_locate_refuses_to_write_over_its_input(three_wire_csv, capsys):
    before = three_wire_csv.read_bytes()
    assert main(["locate", "paper-3wire", str(three_wire_csv), "-o", str(three_wire_csv)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: -o ") and "is the input file DATA" in err
    assert err.count("\n") == 1
    assert three_wire_csv.read_bytes() == before
