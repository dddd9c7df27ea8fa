"""``wirecal compensate``: both output forms, per-row status, exit codes, bad input."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.io import load_robot, save_robot
from wirecal.simulation import robot_with_errors

DELTA_DEG = 0.2  # waist zero offset of the "calibrated" robot (≤ 7.2 mm at the targets)
MM_DEG = ("--length-unit", "mm", "--angle-unit", "deg")  # for target files without a unit line


@pytest.fixture()
def calibrated(tmp_path):
    # A calibrated SE4300 whose only change is θ1,offset + 0.2°: by hand the corrected q1 is
    # atan2(y, x) − 0.3°, q2, q3, q4 as the nominal solution, and the filtered target is the
    # target turned by −0.2° about the base z axis.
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
    assert "warning: 1 of 2 targets could not be compensated (lines 3 (unreachable))" in err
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


# --- correction limits (issue 12.3) ------------------------------------------------------

UR5_TARGETS = "# length_unit: mm, angle_unit: deg\npoint,x,y,z\nA,300,-200,400\nB,400,100,300\n"


def _ur5_calibrated(tmp_path, change_mm=400.0, plausibility=None):
    """A 'calibrated' UR5 file whose j1.d is changed by ``change_mm`` (RobotModel API)."""
    from wirecal.kinematics import robot_parameter_names

    robot = load_robot("ur5")
    vector = robot.parameter_vector().copy()
    vector[robot_parameter_names(robot).index("j1.d")] += change_mm * 1e-3
    changed = robot.with_parameter_vector(vector)
    if plausibility is not None:
        changed = changed.replace(metadata={"identification": {"plausibility": plausibility}})
    path = tmp_path / "cal.yaml"
    save_robot(changed, path)
    return str(path)


def test_a_400_mm_calibration_change_is_refused_with_exit_2_and_nothing_written(tmp_path, capsys):
    # j1.d + 400 mm shifts every TCP by 400 mm along base z: the correction of every target
    # is 400 mm (by hand), 40 × the 10 mm default limit.
    cal = _ur5_calibrated(tmp_path)
    targets = _write(tmp_path / "t.csv", UR5_TARGETS)
    out = tmp_path / "out.csv"
    rc, stdout, err = _run(capsys, targets, "--nominal", "ur5", "--calibrated", cal, "-o", out)
    assert rc == 2 and not out.exists() and stdout == ""
    assert err.count("\n") == 1
    assert err.startswith(
        "error: " + targets + ": line 3 (target A): correction 400 mm exceeds the limit of 10 mm"
    )
    assert "2 of 2 targets refused (lines 3, 4)" in err and "--max-correction" in err


def test_a_larger_correction_is_allowed_deliberately_or_the_rows_written_as_refused(
    tmp_path, capsys
):
    cal = _ur5_calibrated(tmp_path)
    targets = _write(tmp_path / "t.csv", UR5_TARGETS)
    out = tmp_path / "out.csv"
    base = (targets, "--nominal", "ur5", "--calibrated", cal, "-o", out)
    rc, stdout, err = _run(capsys, *base, "--max-correction", "500")
    assert rc == 0, err
    assert "correction max 400.000 mm, mean 400.000 mm, limit 500 mm" in stdout
    rows = _rows(out)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    np.testing.assert_allclose([float(r["shift_mm"]) for r in rows], 400.0, atol=1e-6)  # mm
    np.testing.assert_allclose([float(r["z"]) for r in rows], [0.0, -100.0], atol=1e-6)  # mm
    rc, _, err = _run(capsys, *base, "--skip-refused")
    assert rc == 0 and "2 of 2 targets could not be compensated" in err
    rows = _rows(out)
    assert [r["status"] for r in rows] == ["correction_too_large"] * 2
    assert rows[0]["q1"] == "" and rows[0]["x"] == ""  # nothing to send to the robot
    np.testing.assert_allclose([float(r["shift_mm"]) for r in rows], 400.0, atol=1e-6)  # mm
    rc, _, _ = _run(capsys, *base, "--skip-refused", "--strict")
    assert rc == 1


def test_a_small_calibration_change_passes_the_default_limit(tmp_path, capsys):
    cal = _ur5_calibrated(tmp_path, change_mm=2.0)
    targets = _write(tmp_path / "t.csv", UR5_TARGETS)
    out = tmp_path / "out.csv"
    rc, _, err = _run(capsys, targets, "--nominal", "ur5", "--calibrated", cal, "-o", out)
    assert rc == 0 and err == ""
    np.testing.assert_allclose([float(r["shift_mm"]) for r in _rows(out)], 2.0, atol=1e-6)  # mm
    # and the same change refused under a 1.5 mm limit
    rc, _, err = _run(
        capsys,
        targets,
        "--nominal",
        "ur5",
        "--calibrated",
        cal,
        "-o",
        out,
        "--max-correction",
        "1.5",
    )
    assert rc == 2 and "correction 2 mm exceeds the limit of 1.5 mm" in err


def test_corrected_axis_values_outside_the_limits_are_refused_unless_allowed(tmp_path, capsys):
    # (1800 cos 170°, 1800 sin 170°, 300) mm needs q1 = 170°, outside the waist's ±160°.
    x, y = (float(1800 * f(np.radians(170))) for f in (np.cos, np.sin))
    targets = _write(tmp_path / "t.csv", f"point,x,y,z\nP1,1500,300,500\nP2,{x!r},{y!r},300\n")
    out = tmp_path / "out.csv"
    base = (targets, "--nominal", "se4300", "--calibrated", "se4300", "-o", out, *MM_DEG)
    rc, _, err = _run(capsys, *base)
    assert rc == 2 and not out.exists() and err.count("\n") == 1
    assert "t.csv: line 3 (target P2): corrected axis q1 = 170 deg is outside its limits" in err
    assert "--allow-out-of-limits" in err
    rc, stdout, err = _run(capsys, *base, "--allow-out-of-limits")
    assert rc == 0, err
    assert [r["status"] for r in _rows(out)] == ["ok", "ok"]
    assert "1 of 2 targets keep axis values outside the axis limits" in stdout
    np.testing.assert_allclose(float(_rows(out)[1]["q1"]), 170.0, atol=1e-6)  # deg


def test_a_failing_plausibility_block_is_flagged_on_stderr_and_in_the_output(tmp_path, capsys):
    block = {
        "ok": False,
        "flags": [{"name": "j1.d", "unit": "mm", "change": 2.0, "tolerance": 1.0}],
        "summary": "j1.d changed 2 mm, over its 1 mm tolerance.",
    }
    cal = _ur5_calibrated(tmp_path, change_mm=2.0, plausibility=block)
    targets = _write(tmp_path / "t.csv", UR5_TARGETS)
    out = tmp_path / "out.csv"
    rc, _, err = _run(capsys, targets, "--nominal", "ur5", "--calibrated", cal, "-o", out)
    assert rc == 0
    line = (
        f"calibrated robot {cal} failed its plausibility check (j1.d): j1.d changed 2 mm, over "
        "its 1 mm tolerance."
    )
    assert f"warning: {line}" in err
    assert out.read_text().splitlines()[1] == f"# {line}"
    assert [r["status"] for r in _rows(out)] == ["ok", "ok"]
    # a passing block (or none) says nothing
    cal = _ur5_calibrated(tmp_path, change_mm=2.0, plausibility={"ok": True, "flags": []})
    rc, _, err = _run(capsys, targets, "--nominal", "ur5", "--calibrated", cal, "-o", out)
    assert rc == 0 and err == "" and not out.read_text().splitlines()[1].startswith("#")


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--max-correction", "0", "--max-correction: expected a length > 0 mm, got 0.0"),
        ("--max-correction", "nan", "--max-correction: expected a length > 0 mm, got nan"),
        ("--max-angle-correction", "-1", "--max-angle-correction: expected an angle > 0 deg"),
    ],
)
def test_bad_limits_exit_2_with_one_line(tmp_path, capsys, flag, value, message):
    targets = _write(tmp_path / "t.csv", "x,y,z\n1500,0,500\n")
    out = tmp_path / "o.csv"
    rc, _, err = _run(
        capsys, targets, "--nominal", "se4300", "--calibrated", "se4300", "-o", out, flag, value
    )
    assert rc == 2 and message in err and err.count("\n") == 1 and not out.exists()


def test_boolean_options_are_shown_as_flags(capsys):
    assert main(["compensate", "--help"]) == 0
    text = capsys.readouterr().out
    for flag in ("--strict", "--skip-refused", "--allow-out-of-limits"):
        (line,) = [ln for ln in text.splitlines() if flag + " " in ln]
        assert "<bool>" not in line and "--no-" not in line, line


def test_no_target_compensated_is_an_error_and_writes_nothing(tmp_path, calibrated, capsys):
    # found by review: a calibrated robot in another base frame made every row unreachable and
    # the command wrote a file of empty cells with exit 0
    targets = _write(tmp_path / "t.csv", "x,y,z\n9000,0,0\n0,9000,0\n")
    out = tmp_path / "out.csv"
    rc, _, err = _run(
        capsys, targets, "--nominal", "se4300", "--calibrated", calibrated, "-o", out, *MM_DEG
    )
    assert rc == 2 and "none of the 2 targets could be compensated" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
