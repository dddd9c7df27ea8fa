"""``wirecal evaluate``: statistics and ISO 9283 AP/RP before/after, worked out by hand on a
small data set; best-fit registration; the JSON for ``wirecal report``; bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.io import load_result_json, load_robot, save_robot, write_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import Dataset
from wirecal.report import render_report
from wirecal.simulation import robot_with_errors

D2R = np.pi / 180
Q_A = np.array([10.0, 20.0, -40.0, 0.0]) * D2R
Q_B = np.array([-30.0, 5.0, -20.0, 0.0]) * D2R
# Offsets of the measured points from the nominal FK [mm], cycle by cycle.
OFF_A = np.array([[1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]])
OFF_B = np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 0, 3.0]])


def _hand_data(tmp_path, split=None, extra_row=False):
    """Rows interleaved cycle by cycle: A, B, A, B, A, B (points in the base frame)."""
    nominal = load_robot("se4300")
    q = np.array([Q_A, Q_B] * 3)
    off = np.array([OFF_A[0], OFF_B[0], OFF_A[1], OFF_B[1], OFF_A[2], OFF_B[2]]) * 1e-3
    ids = np.array(["A", "B"] * 3)
    if extra_row:  # a calibration row with a 1 m error that must be ignored
        q = np.vstack([q, Q_A])
        off = np.vstack([off, [1.0, 0, 0]])
        ids = np.append(ids, "C")
        split = ["validation"] * 6 + ["calibration"]
    points = tcp_positions(nominal, q) + off
    path = tmp_path / "val.csv"
    write_measurements(path, Dataset(q=q, points=points, point_ids=ids, split=split), nominal)
    return path


@pytest.fixture()
def after(tmp_path):
    # j1.d + 1 mm moves every TCP by +1 mm along the base z axis (d1 translates the chain).
    path = tmp_path / "after.yaml"
    save_robot(robot_with_errors(load_robot("se4300"), {"j1.d": 1e-3}), path)
    return str(path)


def _run(capsys, *args):
    rc = main(["evaluate", *map(str, args)])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_statistics_and_iso_metrics_match_the_hand_computation(tmp_path, after, capsys):
    data = _hand_data(tmp_path)
    out = tmp_path / "ev.json"
    rc, stdout, err = _run(capsys, "se4300", data, "--robot-after", after, "--json", out)
    assert rc == 0, err
    assert "2 poses × 3 cycles = 6 rows" in stdout
    d = json.loads(out.read_text())
    val = d["validation"]
    # before: errors A 1, 1, 1; B 1, 1, 3 mm
    np.testing.assert_allclose(val["per_pose_before_mm"], [1, 1, 1, 1, 1, 3], atol=1e-9)  # mm
    s = val["stats"]["position_before"]
    np.testing.assert_allclose(
        [s["max_mm"], s["mean_mm"], s["std_mm"], s["rms_mm"]],
        [3.0, 4 / 3, np.sqrt(2 / 3), np.sqrt(14 / 6)],
        atol=1e-9,
    )  # mm
    # after (FK + 1 mm in z): A |(1, 0, −1)| = √2; B 0, 2, 2 mm
    r2 = np.sqrt(2)
    np.testing.assert_allclose(val["per_pose_after_mm"], [r2, 0, r2, 2, r2, 2], atol=1e-9)  # mm
    iso = d["iso9283"]
    assert iso["poses"] == ["A", "B"] and iso["n_cycles"] == 3
    # AP: mean offset A (1, 0, 0) → 1 mm; B (0, 0, 1) → 1 mm; after: A √2, B 0
    np.testing.assert_allclose(iso["before"]["ap_p_mm"], [1.0, 1.0], atol=1e-9)  # mm
    np.testing.assert_allclose(iso["before"]["ap_z_mm"], [0.0, 1.0], atol=1e-9)  # mm
    np.testing.assert_allclose(iso["after"]["ap_p_mm"], [r2, 0.0], atol=1e-9)  # mm
    # RP: A all cycles equal → 0; B l = 0, 2, 2: l̄ = 4/3, S_l = √(4/3) → 4/3 + 3√(4/3)
    np.testing.assert_allclose(iso["rp_mm"], [0.0, 4 / 3 + 3 * np.sqrt(4 / 3)], atol=1e-9)  # mm
    assert d["registration"]["before"]["method"] == "none"
    np.testing.assert_allclose(d["registration"]["before"]["meas2base_mm_deg"], 0.0, atol=1e-12)


def test_only_validation_rows_are_used_when_the_file_marks_them(tmp_path, capsys):
    data = _hand_data(tmp_path, extra_row=True)
    out = tmp_path / "ev.json"
    rc, _, err = _run(capsys, "se4300", data, "--json", out)
    assert rc == 0, err
    d = json.loads(out.read_text())
    assert d["n_poses"] == 6 and d["iso9283"]["poses"] == ["A", "B"]
    np.testing.assert_allclose(
        d["validation"]["stats"]["position_before"]["max_mm"], 3.0, atol=1e-9
    )


def test_best_fit_registration_removes_a_rigid_motion_of_the_points(tmp_path, after, capsys):
    # Points = a rigid motion of the nominal FK: best-fit makes the nominal exact, and the
    # after model too (its +1 mm z shift is rigid) — it flatters both models.
    nominal = load_robot("se4300")
    q = np.array([Q_A, Q_B, [60 * D2R, 30 * D2R, -10 * D2R, 0], [0, 40 * D2R, -70 * D2R, 0]])
    c, s = np.cos(0.4), np.sin(0.4)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    points = tcp_positions(nominal, q) @ rot.T + [0.5, -0.2, 0.1]
    path = tmp_path / "moved.csv"
    write_measurements(path, Dataset(q=q, points=points), nominal)
    out = tmp_path / "ev.json"
    rc, _, err = _run(
        capsys, "se4300", path, "--robot-after", after, "--registration", "best-fit", "--json", out
    )
    assert rc == 0, err
    d = json.loads(out.read_text())
    np.testing.assert_allclose(d["validation"]["per_pose_before_mm"], 0.0, atol=1e-9)  # mm
    np.testing.assert_allclose(d["validation"]["per_pose_after_mm"], 0.0, atol=1e-9)  # mm
    # the fitted meas2base undoes the motion: rotation −0.4 rad about z
    np.testing.assert_allclose(
        d["registration"]["before"]["meas2base_mm_deg"][5], -np.degrees(0.4), atol=1e-9
    )  # deg
    rc, _, _ = _run(capsys, "se4300", path, "--registration", "none")
    assert rc == 0


def test_the_json_renders_in_the_report(tmp_path, after, capsys):
    data = _hand_data(tmp_path)
    out = tmp_path / "ev.json"
    assert _run(capsys, "se4300", data, "--robot-after", after, "--json", out)[0] == 0
    html = render_report([load_result_json(out)])
    assert "Validation statistics" in html and "<td>position error (TCP)</td><td>after</td>" in html


def test_cycles_of_unequal_length_are_rejected_naming_the_pose_and_rows(tmp_path, capsys):
    nominal = load_robot("se4300")
    q = np.array([Q_A, Q_B, Q_A, Q_B, Q_A])
    ids = np.array(["A", "B", "A", "B", "A"])
    path = tmp_path / "uneven.csv"
    write_measurements(path, Dataset(q=q, points=tcp_positions(nominal, q), point_ids=ids), nominal)
    out = tmp_path / "ev.json"
    rc, _, err = _run(capsys, "se4300", path, "--json", out)
    assert rc == 2
    assert "uneven.csv: point 'B' has 2 cycles (lines 4, 6) but point 'A' has 3" in err
    assert not out.exists()


def test_a_pose_whose_cycles_have_different_axis_values_is_rejected(tmp_path, capsys):
    nominal = load_robot("se4300")
    q = np.array([Q_A, Q_A + np.array([0, 0.1 * D2R, 0, 0])])
    path = tmp_path / "mixed.csv"
    write_measurements(
        path, Dataset(q=q, points=tcp_positions(nominal, q), point_ids=["A", "A"]), nominal
    )
    rc, _, err = _run(capsys, "se4300", path)
    assert rc == 2
    # line 1 declares the units, line 2 is the header: the data rows are lines 3 and 4
    assert "mixed.csv: line 4, column 'q2': point 'A' repeats the pose of line 3" in err
    assert "differs by 0.1 deg (more than 0.01 deg)" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--registration", "kabsch"], "--registration: expected one of none, best-fit, axis"),
        (["--registration", "axis"], "--registration axis needs --sweeps SWEEPS.csv"),
        (["--sweeps", "s.csv"], "--sweeps is used only with --registration axis"),
        (["--robot-after", "ur5"], "differ from se4300's"),
        (["--axis-tol", "-1"], "--axis-tol and --sweep-tol must be >= 0 deg"),
    ],
)
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, args, message):
    data = _hand_data(tmp_path)
    rc, _, err = _run(capsys, "se4300", data, *args)
    assert rc == 2 and message in err and err.count("\n") == 1


# --- registration and quantity stated (issue 12.4) ----------------------------------------


def test_the_json_and_the_table_state_one_registration_and_the_quantity(tmp_path, after, capsys):
    data = _hand_data(tmp_path)
    out = tmp_path / "ev.json"
    rc, stdout, err = _run(capsys, "se4300", data, "--robot-after", after, "--json", out)
    assert rc == 0, err
    val = json.loads(out.read_text())["validation"]
    assert val["quantity"] == "position error" and val["points"] == "measured TCP points"
    assert val["registration"] == "given frame: points taken as in the base frame"
    assert val["registration_method"] == "none"
    flat = " ".join(stdout.split())  # the table title wraps at 80 columns
    assert "TCP position error (mm)" in flat
    assert "registration, before and after: given frame: points taken as in the base frame" in flat
    rc, stdout, _ = _run(
        capsys, "se4300", data, "--robot-after", after, "--registration", "best-fit", "--json", out
    )
    val = json.loads(out.read_text())["validation"]
    text = "best-fit rigid frame fitted with each robot on the validation points"
    assert rc == 0 and val["registration"] == text and text in " ".join(stdout.split())


# --- rows whose wire readings cannot be located (issue 13.5) ------------------------------


def _wire_data(tmp_path, blank_lines=()):
    """Exact 3-wire readings of the nominal SE4300 at Q_A, Q_B, 3 cycles each (lines 3–8);
    the w2 cell of each line in ``blank_lines`` is left empty (2 readings: not locatable)."""
    from wirecal.io import load_rig
    from wirecal.measurement import rig_readings

    q = np.array([Q_A, Q_B] * 3)
    readings = rig_readings(load_rig("paper-3wire"), tcp_positions(load_robot("se4300"), q))
    lines = ["# length_unit: mm, angle_unit: deg", "point,q1,q2,q3,q4,w1,w2,w3"]
    for k, (qk, rk) in enumerate(zip(np.degrees(q), readings * 1e3, strict=True)):
        cells = [repr(float(v)) for v in rk]
        if k + 3 in blank_lines:
            cells[1] = ""
        lines.append(",".join(["AB"[k % 2], *(repr(float(v)) for v in qk), *cells]))
    path = tmp_path / "wires.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_rows_that_cannot_be_located_are_left_out_and_listed_by_line(tmp_path, after, capsys):
    # Line 5 is the second cycle of pose A. Without it: A has 2 cycles, B 3; the readings are
    # exact, so before = 0 mm everywhere and after (j1.d + 1 mm) = 1 mm at every row.
    data = _wire_data(tmp_path, blank_lines=(5,))
    out = tmp_path / "ev.json"
    args = ("se4300", data, "--rig", "paper-3wire", "--robot-after", after, "--json", out)
    rc, stdout, err = _run(capsys, *args)
    assert rc == 0, err
    assert err.count("\n") == 1
    assert err == (
        f"warning: {data}: left out 1 of 6 rows whose wire readings could not be located: "
        "lines 5 (too_few_readings)\n"
    )
    assert "2 poses × 2–3 cycles = 5 rows (1 left out)" in " ".join(stdout.split())
    d = json.loads(out.read_text())
    val = d["validation"]
    assert val["left_out"] == [{"line": 5, "status": "too_few_readings"}]
    assert val["points"] == "TCP points located from wire readings"
    assert val["registration"] == "given frame: the rig file's placement"
    assert d["n_poses"] == 5
    assert d["iso9283"]["cycles_per_pose"] == [2, 3] and d["iso9283"]["poses"] == ["A", "B"]
    np.testing.assert_allclose(val["per_pose_before_mm"], 0.0, atol=1e-6)  # mm
    np.testing.assert_allclose(val["per_pose_after_mm"], 1.0, atol=1e-6)  # mm
    np.testing.assert_allclose(d["iso9283"]["after"]["ap_p_mm"], [1.0, 1.0], atol=1e-6)  # mm
    np.testing.assert_allclose(d["iso9283"]["rp_mm"], [0.0, 0.0], atol=1e-6)  # mm


def test_strict_refuses_rows_that_cannot_be_located(tmp_path, capsys):
    data = _wire_data(tmp_path, blank_lines=(5, 8))
    out = tmp_path / "ev.json"
    rc, _, err = _run(capsys, "se4300", data, "--rig", "paper-3wire", "--strict", "--json", out)
    assert rc == 2 and not out.exists() and err.count("\n") == 1
    assert (
        f"{data}: 2 of 6 rows whose wire readings could not be located "
        "(lines 5 (too_few_readings), 8 (too_few_readings))"
    ) in err


def test_no_locatable_row_at_all_is_an_error(tmp_path, capsys):
    data = _wire_data(tmp_path, blank_lines=range(3, 9))
    rc, _, err = _run(capsys, "se4300", data, "--rig", "paper-3wire")
    assert rc == 2 and err.count("\n") == 1 and "no row is left to evaluate" in err


def test_a_pose_left_with_one_cycle_has_no_repeatability(tmp_path, capsys):
    # pose A keeps only line 7; B (first seen now, on line 4) keeps its 3 cycles
    data = _wire_data(tmp_path, blank_lines=(3, 5))
    out = tmp_path / "ev.json"
    rc, _, err = _run(capsys, "se4300", data, "--rig", "paper-3wire", "--json", out)
    assert rc == 0, err
    iso = json.loads(out.read_text())["iso9283"]
    assert iso["poses"] == ["B", "A"] and iso["cycles_per_pose"] == [3, 1]
    assert iso["rp_mm"][1] is None
    np.testing.assert_allclose(iso["rp_mm"][0], 0.0, atol=1e-6)  # mm


def test_the_strict_option_is_shown_as_a_flag(capsys):
    assert main(["evaluate", "--help"]) == 0
    text = capsys.readouterr().out.splitlines()
    (line,) = [ln for ln in text if ln.lstrip("│ ").startswith("--strict ")]
    assert "<bool>" not in line and "--no-strict" not in line
