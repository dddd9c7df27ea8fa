"""Issue 12 "Must show", end to end through the command line: a tracker (or a wire rig) far
from the robot base keeps the robot's base convention — what trades with the base goes to
the measurement frame — the tool is identified as the tool, and `compensate` with the
calibrated file makes small corrections.

Expected values come from the simulation's inputs (the tracker pose given to ``simulate``,
the true robot written by it), never from the calibration code.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re

import numpy as np
import pytest
import yaml

from wirecal.cli._app import main
from wirecal.geometry import pose_from_transform, transform_from_pose
from wirecal.io import load_robot, save_robot
from wirecal.kinematics import tcp_positions

TRACKER_POSE = (2000.0, 500.0, -300.0, 0.0, 0.0, 30.0)  # tracker2base [mm, deg]
SIMULATED_LENGTH_ERROR_MM = 2.0  # the bound: "within the simulated errors"
SIMULATED_ANGLE_ERROR_DEG = 0.2


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def _params(result_json) -> dict[str, dict]:
    return {p["name"]: p for p in json.loads(result_json.read_text())["parameters"]}


def _targets_in_workspace(tmp_path, n=20, seed=11):
    """Targets the nominal UR5 reaches with moderate joint angles, as a compensate CSV with
    the taught axes (mm, deg)."""
    rng = np.random.default_rng(seed)
    ur5 = load_robot("ur5")
    q = rng.uniform(np.radians(-60), np.radians(60), size=(n, 6))
    q[:, 1] -= np.pi / 2  # arm up, away from the floor
    p = tcp_positions(ur5, q) * 1e3
    path = tmp_path / "targets.csv"
    lines = ["# length_unit: mm, angle_unit: deg", "point,x,y,z,q1,q2,q3,q4,q5,q6"]
    for k in range(n):
        lines.append(
            ",".join(
                [f"T{k}", *(f"{v:.6f}" for v in p[k]), *(f"{v:.6f}" for v in np.degrees(q[k]))]
            )
        )
    path.write_text("\n".join(lines) + "\n")
    return path


def _compensate_shifts(capsys, tmp_path, calibrated) -> np.ndarray:
    targets = _targets_in_workspace(tmp_path)
    out = tmp_path / "corrected.csv"
    code, _, err = run(
        capsys, "compensate", targets, "--nominal", "ur5", "--calibrated", calibrated, "-o", out
    )
    assert code == 0, err
    rows = [r for r in csv.DictReader(line for line in out.open() if not line.startswith("#"))]
    assert all(r["status"] == "ok" for r in rows)
    return np.array([float(r["shift_mm"]) for r in rows])


@pytest.fixture(scope="module")
def tracker_case(tmp_path_factory):
    d = tmp_path_factory.mktemp("tracker")
    assert main(
        [
            "simulate", "--robot", "ur5", "--tracker", "--tracker-pose",
            ",".join(str(v) for v in TRACKER_POSE), "-n", "60", "--validation", "30",
            "--seed", "3", "-o", str(d / "d.csv"), "--truth-out", str(d / "t.yaml"),
        ]
    ) == 0  # fmt: skip
    return d


def test_tracker_far_from_the_base_keeps_j1_nominal_and_recovers_the_tracker_pose(
    tracker_case, capsys
):
    d = tracker_case
    code, out, err = run(
        capsys, "calibrate", "ur5", d / "d.csv", "--model", "position",
        "-o", d / "c.yaml", "--json", d / "c.json",
    )  # fmt: skip
    assert code == 0, err
    nominal, calibrated = load_robot("ur5"), load_robot(d / "c.yaml")
    assert abs(calibrated.joints[0].d - nominal.joints[0].d) * 1e3 < SIMULATED_LENGTH_ERROR_MM
    assert abs(math.degrees(calibrated.joints[0].theta - nominal.joints[0].theta)) < (
        SIMULATED_ANGLE_ERROR_DEG
    )
    p = _params(d / "c.json")
    frame = [p[f"rig.{c}"]["value"] for c in ("x", "y", "z", "rx", "ry", "rz")]
    np.testing.assert_allclose(frame[:3], TRACKER_POSE[:3], atol=SIMULATED_LENGTH_ERROR_MM)  # mm
    np.testing.assert_allclose(frame[3:], TRACKER_POSE[3:], atol=SIMULATED_ANGLE_ERROR_DEG)  # deg
    # the combination is still reported, the frame's side of it identified
    assert "j1.d is not identifiable on its own: it enters only as rig.z − j1.d" in out
    assert p["j1.d"]["status"] == "fixed" and p["rig.z"]["status"] == "identified"
    shifts = _compensate_shifts(capsys, d, d / "c.yaml")
    assert shifts.max() < 5.0, shifts.max()  # [mm]


def test_measured_base_moves_the_tracker_frame_into_the_robot_base(tracker_case, capsys):
    d = tracker_case
    code, _, err = run(
        capsys, "calibrate", "ur5", d / "d.csv", "--base", "measured", "-o", d / "cb.yaml",
    )  # fmt: skip
    assert code == 0, err
    calibrated = load_robot(d / "cb.yaml")
    # base2world with the world = the tracker frame: the inverse of tracker2base
    t = np.array(TRACKER_POSE, dtype=float)
    tracker2base = transform_from_pose([*(t[:3] * 1e-3), *np.radians(t[3:])])
    expected = pose_from_transform(np.linalg.inv(tracker2base))
    base = np.array(calibrated.base)
    np.testing.assert_allclose(base[:3] * 1e3, expected[:3] * 1e3, atol=SIMULATED_LENGTH_ERROR_MM)
    np.testing.assert_allclose(
        np.degrees(base[3:]), np.degrees(expected[3:]), atol=SIMULATED_ANGLE_ERROR_DEG
    )
    assert abs(calibrated.joints[0].d - load_robot("ur5").joints[0].d) < 1e-12


def _rig_file(path, placement):
    from importlib.resources import files

    data = yaml.safe_load(files("wirecal.library").joinpath("rig-paper-3wire.yaml").read_text())
    data["name"], data["placement"] = path.stem, list(placement)
    path.write_text(yaml.safe_dump(data))
    return path


def test_wire_rig_two_metres_away_rotated_30_deg_goes_to_the_frame(tmp_path, capsys):
    # the rig file states the placement roughly (10 mm, 1° off): the old parameter-order
    # rule moved that difference into j1.d and j1.theta
    true_rig = _rig_file(tmp_path / "rig-true.yaml", TRACKER_POSE)
    rough = _rig_file(tmp_path / "rig-rough.yaml", (1990.0, 510.0, -290.0, 0.0, 0.0, 29.0))
    assert main(
        [
            "simulate", "--robot", "ur5", "--rig", str(true_rig), "-n", "60",
            "--validation", "20", "--seed", "3", "-o", str(tmp_path / "w.csv"),
        ]
    ) == 0  # fmt: skip
    code, _, err = run(
        capsys, "calibrate", "ur5", tmp_path / "w.csv", "--model", "wire", "--rig", rough,
        "-o", tmp_path / "c.yaml", "--json", tmp_path / "c.json",
    )  # fmt: skip
    assert code == 0, err
    nominal, calibrated = load_robot("ur5"), load_robot(tmp_path / "c.yaml")
    assert abs(calibrated.joints[0].d - nominal.joints[0].d) * 1e3 < SIMULATED_LENGTH_ERROR_MM
    assert abs(math.degrees(calibrated.joints[0].theta)) < SIMULATED_ANGLE_ERROR_DEG
    p = _params(tmp_path / "c.json")
    frame = [p[f"rig.{c}"]["value"] for c in ("x", "y", "z", "rx", "ry", "rz")]
    np.testing.assert_allclose(frame[:3], TRACKER_POSE[:3], atol=SIMULATED_LENGTH_ERROR_MM)
    np.testing.assert_allclose(frame[3:], TRACKER_POSE[3:], atol=SIMULATED_ANGLE_ERROR_DEG)
    assert _compensate_shifts(capsys, tmp_path, tmp_path / "c.yaml").max() < 5.0


@pytest.fixture(scope="module")
def tool_case(tmp_path_factory):
    """Tracker data of a UR5 carrying a 31 mm SMR on the flange axis; DH errors on joints
    1–5 (joint 6's d and a are indistinguishable from the tool, so the truth keeps them)."""
    d = tmp_path_factory.mktemp("tool")
    ur5 = load_robot("ur5")
    rng = np.random.default_rng(7)
    joints = [
        j
        if k == 5
        else dataclasses.replace(
            j,
            a=j.a + rng.normal(scale=0.5e-3),
            d=j.d + rng.normal(scale=0.5e-3),
            alpha=j.alpha + rng.normal(scale=math.radians(0.05)),
            theta=j.theta + rng.normal(scale=math.radians(0.05)),
        )
        for k, j in enumerate(ur5.joints)
    ]
    truth = ur5.replace(joints=tuple(joints), tool=(0.0, 0.0, 0.031), name="ur5-smr")
    save_robot(truth, d / "truth.yaml")
    assert main(
        [
            "simulate", "--robot", "ur5", "--truth", str(d / "truth.yaml"), "--tracker",
            "--tracker-pose", ",".join(str(v) for v in TRACKER_POSE), "-n", "60",
            "--validation", "20", "--seed", "4", "-o", str(d / "d.csv"),
        ]
    ) == 0  # fmt: skip
    return d, truth


def test_tool_left_out_is_identified_as_the_tool_not_absorbed_into_j6_d(tool_case, capsys):
    d, _ = tool_case
    code, out, err = run(
        capsys, "calibrate", "ur5", d / "d.csv", "-o", d / "c.yaml", "--json", d / "c.json"
    )
    assert code == 0, err
    calibrated = load_robot(d / "c.yaml")
    np.testing.assert_allclose(np.array(calibrated.tool) * 1e3, [0.0, 0.0, 31.0], atol=0.1)  # mm
    assert abs(calibrated.joints[5].d - 0.0823) * 1e3 < 0.5
    # a 31 mm tool the robot file did not have is flagged as a tool change, not hidden
    plaus = json.loads((d / "c.json").read_text())["plausibility"]
    assert [f["name"] for f in plaus["flags"]] == ["tool.z"]
    assert plaus["flags"][0]["cause"] == "frame/tool trade"
    assert "!change" in out


def test_tool_given_as_start_and_tcp_only_keeps_the_robot(tool_case, capsys):
    d, _ = tool_case
    code, _, err = run(
        capsys, "calibrate", "ur5", d / "d.csv", "--tool", "0,0,30", "--tcp-only",
        "-o", d / "tcp.yaml", "--json", d / "tcp.json",
    )  # fmt: skip
    assert code == 0, err
    calibrated, nominal = load_robot(d / "tcp.yaml"), load_robot("ur5")
    assert calibrated.joints == nominal.joints  # the robot stays as given
    # the tool from the TCP routine: within the DH errors left in the robot (~0.5 mm each)
    np.testing.assert_allclose(np.array(calibrated.tool) * 1e3, [0.0, 0.0, 31.0], atol=3.0)
    p = _params(d / "tcp.json")
    assert {n for n, v in p.items() if v["status"] == "identified"} == {
        "tool.x", "tool.y", "tool.z", "rig.x", "rig.y", "rig.z", "rig.rx", "rig.ry", "rig.rz"
    }  # fmt: skip
    assert p["tool.z"]["nominal"] == pytest.approx(30.0)  # started from --tool


def test_a_400_mm_change_is_flagged_in_table_json_and_calibrated_file(tmp_path, capsys):
    ur5 = load_robot("ur5")
    joints = list(ur5.joints)
    j3 = joints[2]
    joints[2] = dataclasses.replace(j3, a=j3.a + 0.4)
    save_robot(ur5.replace(joints=tuple(joints)), tmp_path / "truth.yaml")
    assert main(
        [
            "simulate", "--robot", "ur5", "--truth", str(tmp_path / "truth.yaml"),
            "--tracker", "-n", "40", "--seed", "5", "-o", str(tmp_path / "d.csv"),
        ]
    ) == 0  # fmt: skip
    # a 400 mm change no frame/tool trade explains is refused as a calibrated robot ...
    code, out, err = run(
        capsys, "calibrate", "ur5", tmp_path / "d.csv", "-o", tmp_path / "c.yaml",
        "--json", tmp_path / "c.json",
    )  # fmt: skip
    assert code == 2 and "j3.a; cause: bad data" in err and "--force" in err
    assert not (tmp_path / "c.yaml").exists() and not (tmp_path / "c.json").exists()
    # ... and, written deliberately, it is flagged in the table, the JSON and the file
    code, out, err = run(
        capsys, "calibrate", "ur5", tmp_path / "d.csv", "-o", tmp_path / "c.yaml",
        "--json", tmp_path / "c.json", "--force",
    )  # fmt: skip
    assert code == 0, err
    row = next(line for line in out.splitlines() if "j3.a" in line and "!change" in line)
    assert "-392.2500" in row
    said = re.search(
        r"j3\.a changed by ([0-9.]+) mm \(tolerance 5\.000 mm\)", " ".join(out.split())
    )
    assert said and float(said.group(1)) == pytest.approx(400.0, abs=0.05)
    data = json.loads((tmp_path / "c.json").read_text())
    entry = next(p for p in data["parameters"] if p["name"] == "j3.a")
    assert entry["exceeds_tolerance"] is True and entry["tolerance"] == pytest.approx(5.0)
    assert entry["error"] == pytest.approx(400.0, abs=0.05)
    assert data["plausibility"]["ok"] is False
    flag = next(f for f in data["plausibility"]["flags"] if f["name"] == "j3.a")
    assert flag["cause"] == "bad data" and flag["change"] == pytest.approx(400.0, abs=0.05)
    block = yaml.safe_load((tmp_path / "c.yaml").read_text())["identification"]["plausibility"]
    assert block["ok"] is False and "j3.a" in [f["name"] for f in block["flags"]]
