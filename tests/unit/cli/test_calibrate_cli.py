"""``wirecal calibrate`` end to end on simulated files: the calibrated YAML is closer to the
truth than the nominal robot, the JSON has its blocks, the table is printed, the validation
rows are evaluated; tracker points, located 3-wire points, raw wire readings, the 1D wire;
and the file dialects of real controllers and loggers."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from calibrate_cases import (
    MM,
    TRACKER2BASE,
    new_poses,
    nominal,
    tcp,
    tcp_error_after_rigid_fit,
    tracker_dataset,
    truth,
    wire_dataset,
    write,
)

from wirecal.cli._app import main
from wirecal.geometry import transform_from_pose
from wirecal.io import load_rig, load_robot, read_measurements


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, " ".join(out.out.split()), out.err


@pytest.fixture(scope="module")
def tracker_csv(tmp_path_factory):
    return write(tmp_path_factory.mktemp("tracker") / "tracker.csv", tracker_dataset())


@pytest.fixture(scope="module")
def tracker_run(tracker_csv, tmp_path_factory):
    """One calibration of the tracker file, shared by the checks below."""
    folder = tmp_path_factory.mktemp("out")
    out, res = folder / "cal.yaml", folder / "res.json"
    code = main(
        [
            "calibrate",
            "se4300",
            str(tracker_csv),
            "--model",
            "position",
            "--sigma",
            "0.02",
            "-o",
            str(out),
            "--json",
            str(res),
        ]
    )
    return code, out, res


def _identified_frame(data) -> np.ndarray:
    """rig2base identified in a result JSON, as a 4×4 transform [m]."""
    params = {p["name"]: p["value"] for p in data["parameters"]}
    pose = [params[f"rig.{k}"] for k in ("x", "y", "z", "rx", "ry", "rz")]
    return transform_from_pose(np.array(pose) * np.array([MM] * 3 + [np.pi / 180] * 3))


def _to_frame(points_in_base, frame2base) -> np.ndarray:
    return (points_in_base - frame2base[:3, 3]) @ frame2base[:3, :3]


def test_position_model_writes_a_calibrated_robot_closer_to_the_truth(tracker_run):
    code, out, _ = tracker_run
    assert code == 0
    calibrated = load_robot(out)
    q = new_poses()
    before = np.linalg.norm(tcp(nominal(), q) - tcp(truth(), q), axis=1)
    # the TCP as the tracker sees it: the d5 error (+2 mm along z0) trades with the
    # tracker height, whose side is identified, so compare through each frame
    frame = _identified_frame(json.loads(tracker_run[2].read_text()))
    seen = _to_frame(tcp(calibrated, q), frame)
    after = np.linalg.norm(
        seen - _to_frame(tcp(truth(), q), transform_from_pose(TRACKER2BASE)), axis=1
    )
    assert before.mean() > 2.0 * MM  # the paper's errors: a few mm
    # 40 tracker poses with σ = 0.02 mm: some hundredths of a mm over the whole range
    assert after.mean() < 0.05 * MM
    # 16 with the DH set and the frame, + tool.y (the tool is free by default)
    assert calibrated.metadata["identification"]["rank"] == 17
    assert "j4.a" in calibrated.metadata["identification"]["fixed"]


def test_result_json_has_every_block_and_the_identified_values(tracker_run):
    _, out, res = tracker_run
    data = json.loads(res.read_text())
    for block in (
        "parameters",
        "identifiability",
        "correlation",
        "residuals",
        "validation",
        "nominal_robot",
        "calibrated_robot",
    ):
        assert block in data, block
    assert data["model"] == "position" and data["n_poses"] == 40
    assert data["length_unit"] == "mm" and data["angle_unit"] == "deg"
    params = {p["name"]: p for p in data["parameters"]}
    assert params["j4.a"]["status"] == "fixed" and params["j1.a"]["status"] == "identified"
    # the YAML and the JSON agree: j1.a [mm] of the calibrated joint 1
    np.testing.assert_allclose(
        params["j1.a"]["value"], load_robot(out).joints[0].a / MM, rtol=0, atol=1e-9
    )  # [mm]
    # Table 2: a1 + a4 = 392 + 220 = 612 mm with a4 at its nominal 225 → a1 ≈ 387 mm
    assert abs(params["j1.a"]["value"] - 387.0) < 0.1  # [mm]
    assert data["residuals"]["chi2"]["dof"] == 3 * 40 - 17
    texts = [f["text"] for f in data["identifiability"]["fixed"]]
    assert any("j1.a + j4.a" in t for t in texts)


def test_validation_block_matches_an_independent_evaluation(tracker_run, tracker_csv):
    _, out, res = tracker_run
    data = json.loads(res.read_text())
    val = read_measurements(tracker_csv, nominal()).validation()
    assert val.n_rows == 30
    # after: the calibrated YAML's FK against the points mapped by the identified frame
    params = {p["name"]: p for p in data["parameters"]}
    frame = np.array([params[f"rig.{k}"]["value"] for k in ("x", "y", "z", "rx", "ry", "rz")])
    frame = frame * np.array([MM] * 3 + [np.pi / 180] * 3)
    t = transform_from_pose(frame)
    in_base = val.points @ t[:3, :3].T + t[:3, 3]
    after = np.linalg.norm(tcp(load_robot(out), val.q) - in_base, axis=1) / MM
    block = data["validation"]
    np.testing.assert_allclose(block["per_pose_after_mm"], after, rtol=0, atol=1e-6)  # [mm]
    stats = block["stats"]
    np.testing.assert_allclose(stats["position_after"]["mean_mm"], after.mean(), atol=1e-6)
    np.testing.assert_allclose(stats["position_after"]["max_mm"], after.max(), atol=1e-6)
    assert stats["position_before"]["mean_mm"] > 20 * stats["position_after"]["mean_mm"]
    # the identified frame is the simulated tracker placement (x, y, rx, ry identifiable)
    np.testing.assert_allclose(frame[:2], TRACKER2BASE[:2], atol=0.05 * MM)  # [m]


def test_table_shows_before_after_identified_values_and_what_was_not_identifiable(
    tracker_csv, tmp_path, capsys
):
    code, out, _ = run(capsys, "calibrate", "se4300", tracker_csv, "--sigma", "0.02")
    assert code == 0
    assert "position model, 40 poses, 120 residuals; 17 identifiable of 29 free" in out
    for text in (
        "calibration position residual RMS [mm]",
        "validation position error mean [mm]",
        "validation position error max [mm]",
        "validation position error std [mm]",
        "validation position error rms [mm]",
        "identified parameters",
        "j4.a is not identifiable on its own: it enters only as j1.a + j4.a",
        "j5.d is not identifiable on its own: it enters only as rig.z − j5.d",
        "j1.d is not identifiable on its own: it enters only as rig.z − j1.d",
        "χ² =",
    ):
        assert text in out, text
    assert re.search(r"\│ j1\.a \│ mm \│ 390\.0000 \│ 38[67]\.\d{4} \│", out)


def test_without_output_options_nothing_is_written(tracker_csv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "calibrate", "se4300", tracker_csv)
    assert code == 0 and "wrote" not in out
    assert list(tmp_path.iterdir()) == []


def test_frame_fixed_and_lm_and_a_robust_loss_run_through(tracker_csv, tmp_path, capsys):
    res = tmp_path / "r.json"
    code, out, _ = run(
        capsys,
        "calibrate",
        "se4300",
        tracker_csv,
        "--fix",
        "rig.*",
        "--method",
        "lm",
        "--json",
        res,
    )
    assert code == 0
    data = json.loads(res.read_text())
    # 12 DH + tool.y (the tool is free by default)
    assert data["method"] == "lm" and data["identifiability"]["rank"] == 13
    # the frame stays at the identity, the data are in another frame: a poor fit
    assert data["residuals"]["after_rms_mm"] > 1.0
    code, out, _ = run(capsys, "calibrate", "se4300", tracker_csv, "--loss", "soft_l1")
    assert code == 0 and "outlier" not in out


def test_free_patterns_may_be_repeated_or_comma_separated(tracker_csv, tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    common = ["calibrate", "se4300", tracker_csv]
    assert run(capsys, *common, "--free", "j*.a", "--free", "rig.*", "--json", a)[0] == 0
    assert run(capsys, *common, "--free", "j*.a,rig.*", "--json", b)[0] == 0
    pa, pb = (json.loads(p.read_text())["parameters"] for p in (a, b))
    assert [p["status"] for p in pa] == [p["status"] for p in pb]
    identified = {p["name"] for p in pa if p["status"] == "identified"}
    # with j1.d and j1.theta not free, rig.z and rig.rz have no partner: all 6 frame values
    rig = {f"rig.{k}" for k in ("x", "y", "z", "rx", "ry", "rz")}
    assert identified == {"j1.a", "j2.a", "j3.a", "j5.a"} | rig


def test_a_custom_split_column_selects_the_validation_rows(tracker_csv, tmp_path, capsys):
    renamed = tmp_path / "role.csv"
    text = tracker_csv.read_text().replace(",split\n", ",role\n", 1)
    renamed.write_text(text)
    res = tmp_path / "r.json"
    args = ["calibrate", "se4300", renamed, "--split-column", "role", "--json", res]
    code, out, _ = run(capsys, *args)
    assert code == 0 and "validation position error mean" in out
    assert len(json.loads(res.read_text())["validation"]["per_pose_after_mm"]) == 30


# -- wire rigs ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def three_wire_csv(tmp_path_factory):
    return write(tmp_path_factory.mktemp("wires") / "wires.csv", wire_dataset("paper-3wire"))


def test_distance_model_locates_three_wire_readings_first(three_wire_csv, tmp_path, capsys):
    out = tmp_path / "cal.yaml"
    args = ["calibrate", "se4300", three_wire_csv, "--rig", "paper-3wire", "--model", "distance"]
    code, text, _ = run(capsys, *args, "-o", out)
    assert code == 0
    # 10 DH + tool.y (the tool is free by default; tool.z is invisible to distances)
    assert "distance model, 40 poses, 39 residuals; 11 identifiable of 23 free" in text
    assert "validation distance error mean [mm]" in text
    # distances cannot see the base: compare after the best rigid motion
    q = new_poses()
    before = tcp_error_after_rigid_fit(tcp(nominal(), q), tcp(truth(), q))
    after = tcp_error_after_rigid_fit(tcp(load_robot(out), q), tcp(truth(), q))
    assert after.mean() < 0.2 * before.mean()


def test_wire_model_fits_the_raw_readings_with_the_rig(three_wire_csv, tmp_path, capsys):
    out, res = tmp_path / "cal.yaml", tmp_path / "res.json"
    args = ["calibrate", "se4300", three_wire_csv, "--rig", "paper-3wire", "--model", "wire"]
    code, text, _ = run(capsys, *args, "--sigma", "0.02", "-o", out, "--json", res)
    assert code == 0
    assert "wire model, 40 poses, 120 residuals; 20 identifiable of 32 free" in text
    assert "validation wire reading residual rms [mm]" in text
    data = json.loads(res.read_text())
    assert data["rig"]["name"] == "paper-3wire"
    stats = data["validation"]["stats"]
    assert stats["reading_after"]["rms_mm"] < 0.05  # [mm]: the sensor noise (0.02 mm)
    assert stats["reading_before"]["rms_mm"] > 10 * stats["reading_after"]["rms_mm"]
    assert 0.7 < data["residuals"]["chi2"]["ratio"] < 1.4
    # the true rig is the file's; the d5 error trades with the rig height, whose side is
    # identified: compare the TCP in each rig frame. The new poses span the whole joint
    # range, the calibration poses the waist within ±20°
    q = new_poses()
    rig_true = transform_from_pose(load_rig("paper-3wire").rig2base)
    before = np.linalg.norm(tcp(nominal(), q) - tcp(truth(), q), axis=1)
    seen = _to_frame(tcp(load_robot(out), q), _identified_frame(data))
    after = np.linalg.norm(seen - _to_frame(tcp(truth(), q), rig_true), axis=1)
    # through the identified placement, whose own uncertainty (rig.z, rig.rz now identified)
    # the comparison includes, over a waist range 8× the calibration's: 0.15 mm
    assert after.mean() < 0.15 * MM and after.mean() < 0.05 * before.mean()


def test_position_model_on_located_wire_points_uses_the_rig_placement(
    three_wire_csv, tmp_path, capsys
):
    res = tmp_path / "res.json"
    args = ["calibrate", "se4300", three_wire_csv, "--rig", "paper-3wire", "--json", res]
    code, text, _ = run(capsys, *args)
    assert code == 0 and "position model, 40 poses" in text
    params = {p["name"]: p for p in json.loads(res.read_text())["parameters"]}
    # the frame starts at the placement of the rig file; rig.z trades with j1.d and the
    # frame's side is identified: it takes the +2 mm of d5 (the nominal TCP sits 2 mm low)
    placement_mm = np.array(load_rig("paper-3wire").rig2base[:3]) / MM
    np.testing.assert_allclose(params["rig.x"]["value"], placement_mm[0], atol=0.5)  # [mm]
    np.testing.assert_allclose(params["rig.z"]["value"], placement_mm[2] - 2.0, atol=0.5)  # [mm]
    assert params["rig.z"]["status"] == "identified" and params["j1.d"]["status"] == "fixed"


def test_point_distance_model_on_the_1d_rig(tmp_path, capsys):
    data = write(tmp_path / "one.csv", wire_dataset("paper-1d"))
    out = tmp_path / "cal.yaml"
    args = ["calibrate", "se4300", data, "--rig", "paper-1d", "--model", "point-distance"]
    code, text, _ = run(capsys, *args, "-o", out)
    assert code == 0
    # 14 DH + anchor + offset, + tool.y (the tool is free by default)
    assert "point-distance model, 40 poses, 40 residuals; 15 identifiable" in text
    assert "j1.d is not identifiable on its own: it enters only as w1.anchor.z − j1.d" in text
    q = new_poses()
    before = tcp_error_after_rigid_fit(tcp(nominal(), q), tcp(truth(), q))
    after = tcp_error_after_rigid_fit(tcp(load_robot(out), q), tcp(truth(), q))
    assert after.mean() < 0.2 * before.mean()


# -- file dialects --------------------------------------------------------------------------------


def _values(path):
    return {p["name"]: p["value"] for p in json.loads(path.read_text())["parameters"]}


@pytest.fixture(scope="module")
def reference(tracker_csv, tmp_path_factory):
    res = tmp_path_factory.mktemp("ref") / "ref.json"
    assert main(["calibrate", "se4300", str(tracker_csv), "--json", str(res)]) == 0
    return _values(res)


def _same_fit(path, reference):
    values = _values(path)
    for name, v in reference.items():
        np.testing.assert_allclose(values[name], v, rtol=0, atol=1e-6, err_msg=name)  # [mm, deg]


def test_semicolons_and_decimal_commas(tmp_path, capsys, reference):
    data = write(tmp_path / "eu.csv", tracker_dataset(), sep=";", decimal=",")
    assert ";" in data.read_text().splitlines()[1] and "," in data.read_text().splitlines()[2]
    res = tmp_path / "r.json"
    code, _, err = run(capsys, "calibrate", "se4300", data, "--decimal", ",", "--json", res)
    assert code == 0, err
    _same_fit(res, reference)


def test_joint_angles_in_radians_from_the_command_line(tmp_path, capsys, reference):
    data = write(tmp_path / "rad.csv", tracker_dataset(), angle_unit="rad")
    lines = data.read_text().splitlines()
    assert lines[0] == "# length_unit: mm, angle_unit: rad"
    data.write_text("\n".join(["# length_unit: mm", *lines[1:]]) + "\n")  # as a logger writes
    res = tmp_path / "r.json"
    code, _, err = run(capsys, "calibrate", "se4300", data, "--angle-unit", "rad", "--json", res)
    assert code == 0, err
    _same_fit(res, reference)


def _renamed(tracker_csv, tmp_path):
    names = {"q1": "waist", "q2": "shoulder", "q3": "elbow", "q4": "wrist", "x": "meas_x"}
    lines = tracker_csv.read_text().splitlines()
    header = [names.get(c, c) for c in lines[1].split(",")]
    path = tmp_path / "logger.csv"
    path.write_text("\n".join([lines[0], ",".join(header), *lines[2:]]) + "\n")
    return path, names


def test_columns_mapped_on_the_command_line(tracker_csv, tmp_path, capsys, reference):
    path, names = _renamed(tracker_csv, tmp_path)
    spec = ",".join(f"{k}={v}" for k, v in names.items())
    res = tmp_path / "r.json"
    code, _, err = run(capsys, "calibrate", "se4300", path, "--columns", spec, "--json", res)
    assert code == 0, err
    _same_fit(res, reference)


def test_columns_mapped_in_a_yaml_file(tracker_csv, tmp_path, capsys, reference):
    path, names = _renamed(tracker_csv, tmp_path)
    mapping = tmp_path / "columns.yaml"
    mapping.write_text("".join(f"{k}: {v}\n" for k, v in names.items()))
    res = tmp_path / "r.json"
    code, _, err = run(capsys, "calibrate", "se4300", path, "--columns", mapping, "--json", res)
    assert code == 0, err
    _same_fit(res, reference)
