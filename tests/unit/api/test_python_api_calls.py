"""Issue 11.2: the Python API — each step one call, paths and objects alike, SI values with
mm/deg views, summaries as reprs — checked against values known independently (the true
robot of a noise-free simulation, ISO 9283 metrics worked out by hand, forward kinematics of
the compensated axes)."""

from __future__ import annotations

import json
import subprocess
import sys
from functools import cache

import numpy as np
import pytest

import wirecal
from wirecal import api
from wirecal._errors import DataError, WirecalError
from wirecal.kinematics import tcp_positions


@cache
def robot():
    return api.load_robot("se4300")


#: True errors on parameters the tracker data identify on their own [m, rad]
TRUE_ERRORS = {"j1.a": 0.4e-3, "j2.a": -0.7e-3, "j3.a": 0.5e-3, "j2.theta": 3e-4, "j3.alpha": -2e-4}


@cache
def noise_free():
    from wirecal.simulation import robot_with_errors

    truth = robot_with_errors(robot(), TRUE_ERRORS)
    return api.simulate(robot(), None, n=30, n_validation=8, truth=truth, sigma=0.0, seed=11)


@cache
def noise_free_calibration():
    return api.calibrate(robot(), noise_free())


def test_noise_free_tracker_data_give_back_the_true_robot():
    cal = noise_free_calibration()
    rows = {label: (b, a) for label, b, a in cal.before_after()}
    before, after = rows["validation position error max [mm]"]
    assert before > 0.5  # the errors are visible on the validation poses
    assert after < 1e-8  # and gone: the calibrated robot is the truth
    assert cal.ok and cal.refusal == ""
    found = {p["name"]: p for p in cal.parameters()}
    for name, error in TRUE_ERRORS.items():
        unit = found[name]["unit"]
        change = found[name]["change"] / (1e3 if unit == "mm" else np.degrees(1.0))
        assert change == pytest.approx(error, rel=1e-7), name


def test_values_are_si_and_the_views_are_mm_and_deg():
    cal = noise_free_calibration()
    si = cal.to_dict()["parameters"]
    view = {p["name"]: p for p in cal.parameters()}
    assert view["j2.a"]["unit"] == "mm" and view["j2.alpha"]["unit"] == "deg"
    assert view["j2.a"]["identified"] == pytest.approx(si["j2.a"]["value"] * 1e3, rel=1e-12)
    assert view["j2.alpha"]["identified"] == pytest.approx(
        np.degrees(si["j2.alpha"]["value"]), rel=1e-12, abs=1e-12
    )
    assert si["j2.a"]["nominal"] == pytest.approx(1.22)  # Table 3: a2 = 1220 mm, in m
    json.dumps(cal.to_dict(), allow_nan=False)


def test_the_repr_is_the_before_after_table_not_a_dataclass_dump():
    cal = noise_free_calibration()
    text = repr(cal)
    lines = text.splitlines()
    assert lines[0].startswith("Calibration of 'se4300': position model, 30 poses")
    assert lines[1].startswith("weighting: ")
    assert lines[2].split() == ["quantity", "before", "after"]
    label, b, a = cal.before_after()[0]
    row = next(line for line in lines if line.startswith(label))
    assert row.split()[-2:] == [f"{b:.4g}", f"{a:.4g}"]
    assert "RobotModel(" not in text and "array(" not in text


def test_a_csv_path_and_the_simulation_object_give_the_same_calibration(tmp_path):
    rig = api.load_system("paper-3wire")
    sim = api.simulate(robot(), rig, n=30, n_validation=5, seed=3)
    sim.save(tmp_path / "data.csv")
    from_object = api.calibrate(robot(), sim, model="wire")
    from_files = api.calibrate("se4300", tmp_path / "data.csv", "paper-3wire", model="wire")
    a = {p["name"]: p for p in from_object.parameters()}
    b = {p["name"]: p for p in from_files.parameters()}
    assert a.keys() == b.keys()
    for name in a:  # the CSV holds mm and deg to a few µm / µdeg
        assert b[name]["identified"] == pytest.approx(a[name]["identified"], abs=2e-3)
        assert b[name]["std"] == pytest.approx(a[name]["std"], rel=1e-2, abs=1e-5)


def test_read_data_asks_for_units_the_file_does_not_declare(tmp_path):
    sim = noise_free()
    sim.save(tmp_path / "data.csv")
    lines = (tmp_path / "data.csv").read_text().splitlines()
    assert lines[0].startswith("#") and "length_unit" in lines[0]
    (tmp_path / "bare.csv").write_text("\n".join(lines[1:]) + "\n")
    with pytest.raises(DataError, match=r"bare\.csv.*unit"):
        api.read_data(tmp_path / "bare.csv", robot())
    ds = api.read_data(str(tmp_path / "bare.csv"), "se4300", length_unit="mm", angle_unit="deg")
    np.testing.assert_allclose(ds.points, sim.data.points, atol=1e-6)  # µm in the file
    np.testing.assert_allclose(ds.q, sim.data.q, atol=1e-7)
    # the plausibility checks of the CLI: metres declared as mm are refused
    with pytest.raises(WirecalError):
        api.read_data(tmp_path / "bare.csv", robot(), length_unit="m", angle_unit="deg")


def test_evaluate_gives_the_iso_9283_values_worked_out_by_hand():
    """3 poses × 4 cycles; every attained point = FK + d + e_j with d = (0.3, 0.4, 0) mm and
    cycle offsets e_j = ±0.1 mm along x or y (mean zero): AP_P = |d| = 0.5 mm at every pose,
    l_j = |e_j| = 0.1 mm so S_l = 0 and RP = 0.1 mm; row errors |d + e_j| are
    √(0.4²+0.4²), √(0.2²+0.4²), √(0.3²+0.5²), √(0.3²+0.3²) mm."""
    r = robot()
    q_poses = np.radians([[10.0, 5.0, -5.0, 0.0], [-20.0, 0.0, 10.0, 30.0], [30.0, 10.0, 0.0, 0]])
    q = np.repeat(q_poses, 4, axis=0)
    d = np.array([0.3, 0.4, 0.0]) * 1e-3
    e = np.array([[0.1, 0, 0], [-0.1, 0, 0], [0, 0.1, 0], [0, -0.1, 0]]) * 1e-3
    points = tcp_positions(r, q) + d + np.tile(e, (3, 1))
    from wirecal.measurement import Dataset

    ds = Dataset(q=q, points=points, point_ids=np.repeat([1, 2, 3], 4))
    ev = api.evaluate(r, ds)
    np.testing.assert_allclose(ev.before.ap_p, 0.5e-3, rtol=1e-9)
    np.testing.assert_allclose(ev.rp, 0.1e-3, rtol=1e-9)
    per_cycle = np.sqrt([0.4**2 + 0.4**2, 0.2**2 + 0.4**2, 0.3**2 + 0.5**2, 0.3**2 + 0.3**2])
    np.testing.assert_allclose(ev.before.errors, np.tile(per_cycle, 3) * 1e-3, rtol=1e-9)
    assert ev.poses == (1, 2, 3) and ev.cycles.tolist() == [4, 4, 4]
    assert ev.after is None
    assert "AP_P max" in repr(ev) and "0.5" in repr(ev)
    # the same robot as "after" gives the same numbers
    ev2 = api.evaluate(r, ds, after=r)
    np.testing.assert_allclose(ev2.after.ap_p, ev2.before.ap_p)


def test_compensated_axes_put_the_calibrated_robot_on_the_targets():
    cal = noise_free_calibration()
    targets = np.array([[2.0, 0.3, 0.6], [1.8, -0.4, 0.9], [2.2, 0.0, 0.4]])
    comp = api.compensate(cal, targets)
    assert comp.ok and list(comp.status) == ["ok"] * 3
    np.testing.assert_allclose(tcp_positions(cal.calibrated_robot, comp.q), targets, atol=1e-9)
    np.testing.assert_allclose(tcp_positions(robot(), comp.q), comp.filtered_positions, atol=1e-12)
    np.testing.assert_allclose(
        comp.correction_mm, np.linalg.norm(comp.filtered_positions - targets, axis=1) * 1e3
    )
    assert repr(comp).startswith("Compensation of 3 targets")


def test_a_refused_calibration_is_not_saved_as_a_robot(tmp_path):
    # tolerances of 1 nm on the DH lengths: every real change exceeds them
    cal = api.calibrate(robot(), noise_free(), tolerances={"j*.a": 1e-9})
    assert not cal.ok and "exceed their tolerance" in cal.refusal
    with pytest.raises(DataError, match="calibrated robot not written"):
        cal.save(robot=tmp_path / "cal.yaml", json_file=tmp_path / "cal.json")
    assert not list(tmp_path.iterdir())  # neither file
    cal.save(json_file=tmp_path / "cal.json")
    assert json.loads((tmp_path / "cal.json").read_text())["format"] == "wirecal-result/1"


def test_plan_chooses_measurable_poses_and_saves_them(tmp_path):
    rig = api.load_system("paper-3wire")
    p = api.plan(robot(), rig, 12, n_candidates=80, n_validation=30, seed=2)
    assert p.q.shape == (12, 4) and p.model == "wire"
    assert np.all(robot().within_limits(p.q))
    p.save(tmp_path / "poses.csv")
    from wirecal.io import read_axes

    back = read_axes(tmp_path / "poses.csv", robot())
    np.testing.assert_allclose(back.q, p.q, atol=1e-7)
    assert p.predicted_rms_mm > 0 and "predicted validation TCP error" in repr(p)


def test_html_report_is_one_self_contained_page(tmp_path):
    # an evaluation (two figures) keeps this fast; the notebook tour reports a calibration
    ev = api.evaluate(noise_free_calibration(), noise_free())
    path = api.html_report([ev], tmp_path / "r.html", title="api test")
    text = path.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") and "api test" in text
    assert "<script src" not in text and "<link" not in text  # nothing external


def test_import_wirecal_is_light_and_the_api_is_reexported_lazily():
    code = (
        "import sys, wirecal\n"
        "heavy = [m for m in ('numpy', 'scipy', 'matplotlib', 'wirecal.api') if m in sys.modules]\n"
        "print(heavy)\n"
        "print('calibrate' in dir(wirecal), wirecal.calibrate is __import__('wirecal.api')"
        ".api.calibrate)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[]", "True True"]
    assert set(api.__all__) - {"ModelAccuracy"} <= set(wirecal.__all__)
    with pytest.raises(AttributeError):
        wirecal.no_such_name  # noqa: B018
