"""``wirecal compensate``: both output forms, per-row status, exit codes, bad input."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.io import load_robot, save_robot
from wirecal.simulation import robot_with_errors

DELTA_DEG = 0.3  # waist zero offset of the "calibrated" robot
MM_DEG = ("--length-unit", "mm", "--angle-unit", "deg")  # for target files without a unit line


@pytest.fixture()
def calibrated(tmp_path):
    # A calibrated SE4300 whose only change is θ1,offset + 0.3°: by hand the corrected q1 is
    # atan2(y, x) − 0.3°, q2, q3, q4 as the nominal solution, and the filtered target is the
    # target turned by −0.3° about the base z axis.
    path = tmp_path / "cal.yaml"
    save_robot(robot_with_errors(load_robot("se4300"), {"j1.theta": np.radians(DELTA_DEG)}), path)
    return str(path)


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return str(path)


def _rows(path):
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    return list(csv.DictReader(lines))


def _run(capsys, *args):
    rc = main(["compensate", *map(str, args)])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_writes_corrected_axes_and_filtered_targets(tmp_path, calibrated, capsys):
    targets = _write(
        tmp_path / "t.csv",
        "# length_unit: mm, angle_unit: deg\npoint,x,y,z\nA,1500,300,500\nB,2000,-500,1000\n",
    )
    out = tmp_path / "out.csv"
    rc, stdout, _ = _run(
        capsys, targets, "--nominal", "se4300", "--calibrated", calibrated, "-o", out
    )
    assert rc == 0
    assert "2 of 2 targets compensated (flange yaw (nominal's))" in stdout
    assert out.read_text().startswith("# length_unit: mm, angle_unit: deg\n")
    rows = _rows(out)
    assert [r["row"] for r in rows] == ["3", "4"] and [r["point"] for r in rows] == ["A", "B"]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    xyz = np.array([[1500, 300, 500], [2000, -500, 1000]], dtype=float)
    q1 = np.degrees(np.arctan2(xyz[:, 1], xyz[:, 0])) - DELTA_DEG
    np.testing.assert_allclose([float(r["q1"]) for r in rows], q1, atol=1e-7)  # deg
    c, s = np.cos(np.radians(-DELTA_DEG)), np.sin(np.radians(-DELTA_DEG))
    filtered = np.stack(
        [c * xyz[:, 0] - s * xyz[:, 1], s * xyz[:, 0] + c * xyz[:, 1], xyz[:, 2]], 1
    )
    got = np.array([[float(r[k]) for k in "xyz"] for r in rows])
    np.testing.assert_allclose(got, filtered, atol=1e-6)  # mm
    shift = np.linalg.norm(filtered - xyz, axis=1)
    np.testing.assert_allclose([float(r["shift_mm"]) for r in rows], shift, atol=1e-6)  # mm
    np.testing.assert_allclose([float(r["residual_mm"]) for r in rows], 0.0, atol=1e-6)  # mm


def test_a_six_axis_target_with_orientation_writes_rx_ry_rz(tmp_path, capsys):
    # Nominal = calibrated UR5: the filtered target is the target itself, orientation too.
    targets = _write(tmp_path / "t.csv", "x,y,z,rx,ry,rz\n300,-200,400,180,0,30\n")
    out = tmp_path / "out.csv"
    args = (targets, "--nominal", "ur5", "--calibrated", "ur5", "-o", out, *MM_DEG)
    rc, stdout, _ = _run(capsys, *args)
    assert rc == 0 and "(orientation)" in stdout
    (row,) = _rows(out)
    assert row["status"] == "ok"
    np.testing.assert_allclose([float(row[k]) for k in "xyz"], [300, -200, 400], atol=1e-6)  # mm
    rot = [float(row[k]) for k in ("rx", "ry", "rz")]
    # rx = 180° may come back as −180°: compare as rotations about x
    np.testing.assert_allclose(abs(rot[0]), 180.0, atol=1e-6)  # deg
    np.testing.assert_allclose(rot[1:], [0.0, 30.0], atol=1e-6)  # deg


def test_unreachable_rows_are_written_with_status_and_warned_about(tmp_path, calibrated, capsys):
    targets = _write(tmp_path / "t.csv", "x,y,z\n1500,300,500\n9000,0,0\n")
    out = tmp_path / "out.csv"
    args = (targets, "--nominal", "se4300", "--calibrated", calibrated, "-o", out, *MM_DEG)
    rc, _, err = _run(capsys, *args)
    assert rc == 0
    assert "warning: 1 of 2 targets could not be compensated (rows 3 (unreachable))" in err
    rows = _rows(out)
    assert [r["status"] for r in rows] == ["ok", "unreachable"]
    assert rows[1]["q1"] == "" and rows[1]["x"] == "" and rows[1]["shift_mm"] == ""
    assert float(rows[1]["residual_mm"]) > 5000  # mm still to go
    out.unlink()
    rc, _, _ = _run(capsys, *args, "--strict")
    assert rc == 1 and out.exists()  # --strict: exit 1, file still written


def test_units_declared_in_metres_and_radians_and_decimal_commas_are_read(tmp_path, capsys):
    targets = _write(
        tmp_path / "t.csv", "# length_unit: m, angle_unit: rad\nx;y;z;yaw\n1,5;0;0,5;0\n"
    )
    out = tmp_path / "out.csv"
    rc, _, err = _run(
        capsys,
        targets,
        "--nominal",
        "se4300",
        "--calibrated",
        "se4300",
        "-o",
        out,
        "--decimal",
        ",",
    )
    assert rc == 0, err
    (row,) = _rows(out)
    np.testing.assert_allclose([float(row[k]) for k in "xyz"], [1500, 0, 500], atol=1e-6)  # mm
    np.testing.assert_allclose(float(row["yaw"]), 0.0, atol=1e-9)  # deg


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x,y\n1,2\n", r"t.csv: line 1 \(header\): missing column\(s\) z; a target needs x, y, z"),
        ("x,y,z\n1500,0,500\n1500,a,500\n", r"t.csv: line 3, column 'y': expected a number "),
        (
            "x,y,z\n1500,,500\n",
            r"line 2, column 'y': expected a number \(target position\), got an",
        ),
        ("x,y,z\n1500,0,500,7\n", r"line 2: expected 3 cells as in the header"),
        ("x,y,z,rx,ry\n1,2,3,4,5\n", r"orientation needs all of rx, ry, rz; missing rz"),
        ("x,y,z,rx,ry,rz,yaw\n1,2,3,4,5,6,7\n", r"give either rx, ry, rz or yaw, not both"),
        ("x,y,z,rx,ry,rz\n1500,0,500,0,0,0\n", r"robot 'se4300' has 4 axes, a full orientation"),
        ("x,y,z,q1\n1500,0,500,0\n", r"start axis values need every axis .*missing q2, q3, q4"),
        ("x,y,z\n1500,inf,500\n", r"line 2, column 'y': expected a finite number"),
        ("# comment only\n", r"t.csv: empty file"),
        ("x,y,z\n", r"no data rows after the header"),
    ],
)
def test_bad_targets_exit_2_naming_file_row_and_column_and_write_nothing(
    tmp_path, capsys, text, message
):
    targets = _write(tmp_path / "t.csv", text)
    out = tmp_path / "out.csv"
    rc, _, err = _run(
        capsys, targets, "--nominal", "se4300", "--calibrated", "se4300", "-o", out, *MM_DEG
    )
    assert rc == 2
    assert err.startswith("error: ") and err.count("\n") == 1
    assert re.search(message, err), err
    assert not out.exists()


def test_a_calibrated_robot_with_other_axes_is_rejected(tmp_path, capsys):
    targets = _write(tmp_path / "t.csv", "# length_unit: mm\nx,y,z\n1500,0,500\n")
    rc, _, err = _run(
        capsys, targets, "--nominal", "se4300", "--calibrated", "ur5", "-o", tmp_path / "o.csv"
    )
    assert rc == 2 and "compensation needs the calibrated model of the same robot" in err


def test_a_missing_output_folder_is_reported_before_any_work(tmp_path, capsys):
    targets = _write(tmp_path / "t.csv", "x,y,z\n1500,0,500\n")
    rc, _, err = _run(
        capsys,
        targets,
        "--nominal",
        "se4300",
        "--calibrated",
        "se4300",
        "-o",
        tmp_path / "no/o.csv",
    )
    assert rc == 2 and "folder" in err and "does not exist" in err
