"""``wirecal calibrate`` options and outputs of issues 12 and 13: refusal of a result that
did not converge or whose standard deviations exceed the tolerances (``--force``), one
numbering of outlier poses (file lines), optional per-pose details, the plausibility and
validation blocks, the χ² sentence, ``--tolerance``, a robot file's ``tolerances:``, and
one-line errors for bad option values."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from wirecal.cli._app import main


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, " ".join(out.out.split()), out.err


@pytest.fixture(scope="module")
def tracker_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("tracker")
    args = ["simulate", "--robot", "ur5", "--tracker", "--tracker-pose", "1500,0,0,0,0,10"]
    assert (
        main([*args, "-n", "40", "--validation", "10", "--seed", "2", "-o", str(d / "d.csv")]) == 0
    )
    return d / "d.csv"


def test_a_fit_that_did_not_converge_is_not_written_without_force(tracker_csv, tmp_path, capsys):
    out, res = tmp_path / "c.yaml", tmp_path / "c.json"
    code, text, err = run(
        capsys, "calibrate", "ur5", tracker_csv, "--max-nfev", "1", "-o", out, "--json", res
    )
    assert code == 2
    assert "calibrated robot not written: the solver did not converge" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() and not res.exists()  # both or neither
    assert "identified parameters" in text  # the table still says what was found
    code, text, _ = run(
        capsys, "calibrate", "ur5", tracker_csv, "--max-nfev", "1", "--force", "-o", out,
        "--json", res,
    )  # fmt: skip
    assert code == 0 and out.exists() and res.exists()
    assert "warning: the solver did not converge" in text
    assert json.loads(res.read_text())["plausibility"]["ok"] is False


def test_standard_deviations_beyond_tolerance_refuse_the_calibrated_robot(tmp_path, capsys):
    noisy = tmp_path / "noisy.csv"
    assert main(
        ["simulate", "--robot", "ur5", "--tracker", "--tracker-sigma", "20", "-n", "12",
         "--seed", "9", "-o", str(noisy)]
    ) == 0  # fmt: skip
    out = tmp_path / "c.yaml"
    code, text, err = run(capsys, "calibrate", "ur5", noisy, "-o", out)
    assert code == 2 and not out.exists()
    assert "standard deviation(s) exceed their tolerance" in err
    assert "!std" in text and "weakly determined" in text
    # without -o nothing is passed off as a calibrated robot: the table is shown, exit 0
    assert run(capsys, "calibrate", "ur5", noisy)[0] == 0


def test_outlier_poses_are_named_by_file_line_in_console_and_json(tracker_csv, tmp_path, capsys):
    lines = tracker_csv.read_text().splitlines()
    assert lines[0].startswith("#") and lines[1].startswith("q1,")
    bad_index = 7  # 0-based calibration pose → file line 7 + 3 (comment, header, 1-based)
    cells = lines[2 + bad_index].split(",")
    cells[6] = str(float(cells[6]) + 50.0)  # x 50 mm off
    lines[2 + bad_index] = ",".join(cells)
    data = tmp_path / "bad.csv"
    data.write_text("\n".join(lines) + "\n")
    res = tmp_path / "r.json"
    code, text, err = run(capsys, "calibrate", "ur5", data, "--loss", "soft_l1", "--json", res)
    assert code == 0, err
    assert "outlier poses (left out of the final fit), file lines: 10" in text
    result = json.loads(res.read_text())
    assert result["outlier_poses"] == [10]
    assert result["outlier_pose_indices"] == [bad_index]
    assert "file line" in result["outlier_numbering"]


def test_per_pose_details_are_optional_in_the_json(tracker_csv, tmp_path, capsys):
    full, lean = tmp_path / "full.json", tmp_path / "lean.json"
    assert run(capsys, "calibrate", "ur5", tracker_csv, "--json", full)[0] == 0
    assert run(capsys, "calibrate", "ur5", tracker_csv, "--no-json-detail", "--json", lean)[0] == 0
    a, b = json.loads(full.read_text()), json.loads(lean.read_text())
    assert a["detail"] is True and len(a["residuals"]["per_pose_after_mm"]) == 40
    assert b["detail"] is False
    for key in ("per_pose_before_mm", "per_pose_after_mm", "after_mm"):
        assert key not in b["residuals"]
    assert "calibration_axes_deg" not in a or len(a["calibration_axes_deg"]) == 40
    assert "calibration_axes_deg" not in b and "per_pose_after_mm" not in b["validation"]
    assert b["validation"]["stats"] == a["validation"]["stats"]
    assert lean.stat().st_size < full.stat().st_size


def test_json_states_registration_quantity_plausibility_and_the_chi2_sentence(
    tracker_csv, tmp_path, capsys
):
    res, out = tmp_path / "r.json", tmp_path / "c.yaml"
    code, text, _ = run(
        capsys, "calibrate", "ur5", tracker_csv, "--sigma", "0.015", "--json", res, "-o", out
    )
    assert code == 0
    data = json.loads(res.read_text())
    val = data["validation"]
    assert val["quantity"] == "position error"
    assert val["registration"] == "measurement frame fitted with each robot on the calibration data"
    assert data["residuals"]["registration"] == val["registration"]
    assert "registered alike: measurement frame fitted" in text
    chi2 = data["residuals"]["chi2"]
    assert chi2["interpretation"].startswith("residuals ")
    assert chi2["interpretation"] in text
    entry = next(p for p in data["parameters"] if p["name"] == "j2.a")
    assert entry["tolerance"] == pytest.approx(5.0) and entry["exceeds_tolerance"] is False
    assert entry["std_exceeds_tolerance"] is False
    assert data["plausibility"] == {
        "ok": True,
        "flags": [],
        "summary": "every change and standard deviation within its tolerance",
    }
    block = yaml.safe_load(out.read_text())["identification"]
    assert block["plausibility"]["ok"] is True and block["base"] == "nominal"


def test_wire_model_names_its_quantity_and_shows_located_tcp_errors_beside(tmp_path, capsys):
    data = tmp_path / "w.csv"
    assert main(
        ["simulate", "--robot", "se4300", "--rig", "paper-3wire", "-n", "40", "--validation",
         "15", "--seed", "2", "-o", str(data)]
    ) == 0  # fmt: skip
    res = tmp_path / "r.json"
    code, text, _ = run(
        capsys, "calibrate", "se4300", data, "--rig", "paper-3wire", "--model", "wire",
        "--json", res,
    )  # fmt: skip
    assert code == 0
    assert "calibration wire reading residual RMS [mm]" in text
    assert "validation wire reading residual rms [mm]" in text
    val = json.loads(res.read_text())["validation"]
    assert val["quantity"] == "wire reading residual"
    stats = val["stats"]
    assert {"reading_before", "reading_after", "position_before", "position_after"} <= set(stats)
    assert stats["position_after"]["mean_mm"] < stats["position_before"]["mean_mm"]
    assert "validation position error mean [mm]" in text


def test_tolerance_option_and_robot_file_tolerances_flag_changes(tracker_csv, tmp_path, capsys):
    res = tmp_path / "r.json"
    code, text, _ = run(
        capsys, "calibrate", "ur5", tracker_csv, "--tolerance", "j*.a=0.001", "--json", res
    )
    assert code == 0 and "!change" in text
    flags = json.loads(res.read_text())["plausibility"]["flags"]
    assert flags and all(f["name"].endswith(".a") for f in flags)
    assert all(f["tolerance"] == pytest.approx(0.001) for f in flags)
    # the same through the robot file (mm, as the file declares)
    from wirecal.io import load_robot, robot_to_dict

    d = robot_to_dict(load_robot("ur5"))
    d["tolerances"] = {"j*.a": 0.001}
    robot = tmp_path / "ur5-tight.yaml"
    robot.write_text(yaml.safe_dump(d))
    res2 = tmp_path / "r2.json"
    assert run(capsys, "calibrate", robot, tracker_csv, "--json", res2)[0] == 0
    flags2 = json.loads(res2.read_text())["plausibility"]["flags"]
    assert [f["name"] for f in flags2] == [f["name"] for f in flags]
    assert load_robot(robot).tolerances[0] == ("j1.a", pytest.approx(1e-6))


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--tolerance", "j*.d"], "--tolerance: expected 'pattern=value"),
        (["--tolerance", "j*.d=-1"], "--tolerance: expected 'pattern=value"),
        (["--tolerance", "j9.q=1"], "--tolerance: .*matches no parameter"),
        (["--tool", "1,2"], "--tool: expected three"),
        (["--tool", "1,2,nan"], "--tool: expected three finite"),
        (["--base", "tracker"], "--base: expected one of nominal, measured"),
        (["--tcp-only", "--free", "j*.a"], "--tcp-only .* not both"),
        (["--sigma", "inf"], "--sigma: expected a noise > 0 mm"),
    ],
)
def test_bad_option_values_exit_2_with_one_line(tracker_csv, tmp_path, capsys, args, match):
    import re

    out = tmp_path / "c.yaml"
    code, _, err = run(capsys, "calibrate", "ur5", tracker_csv, *args, "-o", out)
    assert code == 2 and re.search(match, err), err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_sigma_help_states_its_unit_and_default(capsys):
    main(["calibrate", "--help"])
    help_text = " ".join(capsys.readouterr().out.replace("│", " ").split())
    assert "noise σ of one raw measurement in mm" in help_text
    assert "default the rig file's 'noise:' σ, else none" in help_text
    for option in ("--base", "--tool", "--tcp-only", "--tolerance", "--force", "--json-detail"):
        assert option in help_text
    for option in ("--weighting", "--repeatability"):
        assert option in help_text


def test_measured_points_far_away_are_not_absorbed_by_the_robot(tracker_csv, tmp_path, capsys):
    out = tmp_path / "c.yaml"
    assert run(capsys, "calibrate", "ur5", tracker_csv, "-o", out)[0] == 0
    from wirecal.io import load_robot

    cal, nom = load_robot(out), load_robot("ur5")
    assert abs(cal.joints[0].theta - nom.joints[0].theta) < np.radians(0.2)
    assert abs(cal.joints[0].d - nom.joints[0].d) < 2e-3
