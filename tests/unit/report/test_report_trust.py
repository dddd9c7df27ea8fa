"""What the report must not hide or mislabel: the quantity of the validation values (a wire
reading residual is never a "position error"), the ISO 9283 AP/RP and registration of
``wirecal evaluate``, plausibility flags, the χ² interpretation and the solver's stop."""

from __future__ import annotations

import copy
import json
import re

import numpy as np
import pytest
from report_cases import flagged_result, make_result, png_only_figures

from wirecal.cli._app import main
from wirecal.io import load_result_json, load_robot, save_robot, write_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import Dataset
from wirecal.report import render_report
from wirecal.report._trust import solver_text
from wirecal.simulation import robot_with_errors

ALT = re.compile(r'<img src="[^"]*" alt="([^"]*)"')


@pytest.fixture(autouse=True)
def small_figures(monkeypatch) -> None:
    """Every claim of this file is the page's text (alt text included): small PNG figures."""
    png_only_figures(monkeypatch)


@pytest.fixture(scope="module")
def wire_result(tmp_path_factory) -> dict:
    """A real wire-reading calibration through the CLI: the S2 single-wire rig (which cannot
    locate a point, so no TCP error is known), point-distance model, 30 + 10 poses. (A 3-wire
    rig locates its validation points, and calibrate then adds their TCP errors.)"""
    d = tmp_path_factory.mktemp("wire")
    csv, out = d / "w.csv", d / "w.json"
    args = ["simulate", "--rig", "paper-1d", "-n", "30", "--validation", "10"]
    assert main([*args, "--seed", "2", "-o", str(csv)]) == 0
    assert main(["calibrate", "se4300", str(csv), "--rig", "paper-1d", "--model",
                 "point-distance", "--json", str(out)]) == 0  # fmt: skip
    return load_result_json(out)


def test_a_wire_model_result_has_no_axis_or_row_called_position_error(wire_result):
    val = wire_result["validation"]
    assert val["quantity"] == "wire reading residual"
    assert not any(k.startswith("position") for k in val["stats"])  # no TCP errors known
    html = render_report([wire_result])
    alts = ALT.findall(html)
    axis = "wire reading residual (RMS per pose) [mm] against validation pose"
    assert any(axis in a for a in alts)
    # nowhere: not on an axis (alt text = the figure's axis labels), a heading or a table row
    assert "position error" not in html
    assert "<h3>Validation: wire reading residual before and after calibration</h3>" in html
    rms = val["stats"]["reading_after"]["rms_mm"]
    assert f'<td>wire reading residual</td><td>after</td><td class="num">{rms:.4f}</td>' in html


def test_tcp_errors_beside_a_wire_result_are_the_only_position_errors_shown(wire_result):
    data = copy.deepcopy(wire_result)
    # a simulation with a truth adds the TCP errors to the statistics (SLICES.md)
    data["validation"]["stats"]["position_before"] = {"max_mm": 3.25, "mean_mm": 1.5}
    data["validation"]["stats"]["position_after"] = {"max_mm": 0.125, "mean_mm": 0.0625}
    html = render_report([data])
    assert not any("position error" in a for a in ALT.findall(html))  # axes: readings
    rows = re.findall(r"<tr>(<td>position error[^<]*</td>.*?)</tr>", html)
    # columns: rms, max (of the readings), then mean
    assert rows == [
        '<td>position error (TCP)</td><td>before</td><td class="num">—</td>'
        '<td class="num">3.2500</td><td class="num">1.5000</td>',
        '<td>position error (TCP)</td><td>after</td><td class="num">—</td>'
        '<td class="num">0.1250</td><td class="num">0.0625</td>',
    ]


def test_an_older_wire_result_without_quantity_is_known_by_its_statistics(wire_result):
    data = copy.deepcopy(wire_result)
    del data["validation"]["quantity"]
    html = render_report([data])
    assert "position error" not in html and "wire reading residual (RMS per pose)" in html


# --- wirecal evaluate: ISO 9283 cycles, AP/RP and the registration -------------------

D2R = np.pi / 180
Q_A = np.array([10.0, 20.0, -40.0, 0.0]) * D2R
Q_B = np.array([-30.0, 5.0, -20.0, 0.0]) * D2R


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory) -> dict:
    """``wirecal evaluate --json`` of 2 poses × 3 cycles with hand-set offsets [mm]:
    A always (1, 0, 0); B (0, 0, 1), (0, 0, −1), (0, 0, 3). After: j1.d + 1 mm (+z)."""
    d = tmp_path_factory.mktemp("evaluate")
    nominal = load_robot("se4300")
    q = np.array([Q_A, Q_B] * 3)
    off = np.array([[1, 0, 0], [0, 0, 1], [1, 0, 0], [0, 0, -1], [1, 0, 0], [0, 0, 3]]) * 1e-3
    ids = np.array(["A", "B"] * 3)
    data = d / "val.csv"
    points = tcp_positions(nominal, q) + off
    write_measurements(data, Dataset(q=q, points=points, point_ids=ids), nominal)
    after = d / "after.yaml"
    save_robot(robot_with_errors(nominal, {"j1.d": 1e-3}), after)
    out = d / "ev.json"
    args = ["evaluate", "se4300", str(data), "--robot-after", str(after), "--json", str(out)]
    assert main(args) == 0
    return json.loads(out.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def evaluation_html(evaluation) -> str:
    """The page of the evaluation, rendered once for the three tests that read it."""
    with pytest.MonkeyPatch.context() as mp:
        png_only_figures(mp)
        return render_report([evaluation])


def _row(html: str, first_cell: str) -> list[str]:
    m = re.search(rf"<tr><td>{re.escape(first_cell)}</td>(.*?)</tr>", html)
    assert m, first_cell
    return re.findall(r"<td[^>]*>([^<]*)</td>", m.group(1))


def test_evaluate_json_ap_and_rp_per_pose_appear_in_the_page(evaluation, evaluation_html):
    iso = evaluation["iso9283"]
    html = evaluation_html
    # by hand: AP before = |mean offset| = 1 (A), 1 (B); after (FK + 1 mm z): A √2, B 0;
    # RP (§7.2.2, l̄ + 3 S_l): A 0; B distances 0, 2, 2 from the mean → 4/3 + 3·√(4/3)
    rp_b = 4 / 3 + 3 * np.sqrt(4 / 3)
    expected = {"A": (1.0, 1.0, 0.0, np.sqrt(2), 0.0), "B": (1.0, 0.0, 1.0, 0.0, rp_b)}
    for k, pose in enumerate(iso["poses"]):
        cells = _row(html, pose)
        # columns: AP_P, AP_x, AP_y, AP_z before; AP_P, AP_x, AP_y, AP_z after; RP
        assert len(cells) == 9
        assert cells[0] == f"{iso['before']['ap_p_mm'][k]:.4f}"
        assert cells[4] == f"{iso['after']['ap_p_mm'][k]:.4f}"
        assert cells[8] == f"{iso['rp_mm'][k]:.4f}"
        ap_b, ap_x, ap_z, ap_a, rp = expected[pose]
        shown = [float(c) for c in cells]
        np.testing.assert_allclose(
            [shown[0], shown[1], shown[3], shown[4], shown[8]],
            [ap_b, ap_x, ap_z, ap_a, rp],
            atol=1e-4,
        )  # mm, to the 4 decimals shown
    assert f'<th>RP max [mm]</th><td class="num">{rp_b:.4f}</td>' in html
    assert "<h3>ISO 9283 pose characteristics [mm]</h3>" in html


def test_evaluate_json_registration_block_is_rendered(evaluation, evaluation_html):
    html = evaluation_html
    assert "<h3>Registration of the measured points (meas2base)</h3>" in html
    sentence = evaluation["validation"]["registration"]  # evaluate's sentence, or its method
    shown = {"none": "none: the measured points are taken as given in the base frame"}
    assert f"Registration (the same for before and after): {shown.get(sentence, sentence)}" in (
        html.replace("&#x27;", "'").replace("&quot;", '"')
    )
    for model in ("before", "after"):
        pose = evaluation["registration"][model]["meas2base_mm_deg"]
        cells = _row(html, model)
        assert cells[0] == "none: the measured points are taken as given in the base frame"
        assert [float(c) for c in cells[2:]] == pytest.approx(pose, abs=1e-4)


def test_an_evaluation_section_has_no_fit_badge_parameters_or_fit_caption(
    evaluation, evaluation_html
):
    html = evaluation_html
    assert "converged" not in html and "<h3>Parameters</h3>" not in html
    assert "not used in the fit" not in html
    assert "Measured rows: 2 poses × 3 ISO 9283 cycles" in html
    assert "evaluation only (no identification)" in html
    alts = ALT.findall(html)
    assert alts == ["before and after calibration: position error [mm] against measured row"]


# --- plausibility ------------------------------------------------------------------


def test_a_400_mm_change_is_flagged_at_the_top_of_its_section_and_in_its_row():
    html = render_report([flagged_result()])
    box = html.index('<div class="alert" id="plausibility">')
    assert box < html.index("<h3>Validation:") < html.index("<h3>Parameters</h3>")
    assert "Implausible result: 1 parameter beyond tolerance" in html
    assert '<span class="badge bad">implausible: 1 flagged</span>' in html[:box]
    cells = _row(html[box:], "j1.d")  # the first j1.d row: the box's table
    assert cells[:5] == ["mm", "400.000", "5.000", "38.500", "frame/tool trade"]
    assert "the tracker height went into the robot" in cells[5]
    # the parameter table: the row marked, the change and the tolerance side by side
    row = re.search(r'<tr class="flag"><td>j1\.d</td>(.*?)</tr>', html)
    assert row and "beyond tolerance" in row.group(1)
    assert '<td class="num">400.0000</td><td class="num">38.5000</td>' in row.group(1)
    assert '<td class="num">5.0000</td>' in row.group(1)
    assert html.count('<tr class="flag">') == 1


def test_the_overview_of_several_results_names_the_flagged_one():
    good = make_result(seed=7)  # the flagged one's calibration, without the flag
    good["system"] = "good"
    good["plausibility"] = {"ok": True, "flags": [], "summary": "all changes within tolerance"}
    html = render_report([flagged_result(), good])
    head = html[: html.index('<section id="result-1">')]
    assert "<th>plausibility</th>" in head
    assert "<td>1 flagged</td>" in head and "<td>ok</td>" in head
    assert 'class="badge ok">plausible</span> all changes within tolerance' in html


def test_a_result_without_a_plausibility_block_shows_no_verdict():
    data = make_result(seed=7)
    # results written before the plausibility check existed carry none of its fields
    data.pop("plausibility", None)
    for p in data["parameters"]:
        for key in ("tolerance", "exceeds_tolerance", "std_exceeds_tolerance", "change_checked"):
            p.pop(key, None)
    html = render_report([data])
    assert "plausib" not in html and "beyond tolerance" not in html


def test_chi2_interpretation_is_said_in_a_sentence():
    data = make_result(seed=7)
    data["residuals"]["chi2"]["interpretation"] = (
        "residuals 5.6× the stated noise: unmodelled errors remain"
    )
    html = render_report([data])
    i = html.index("χ² test against the stated noise")
    assert html.index("residuals 5.6× the stated noise: unmodelled errors remain") > i


def test_the_solver_stop_is_said_in_words_without_scipy_jargon():
    data = make_result(seed=7)
    html = render_report([data])
    assert "`" not in html and "termination condition" not in html
    assert '<th>solver</th><td class="">converged: ' in html
    assert solver_text("`xtol` termination condition is satisfied.", True) == (
        "converged: the parameter step became negligible"
    )
    assert solver_text("Both `ftol` and `xtol` termination conditions are satisfied.", True) == (
        "converged: the cost and the parameters stopped changing"
    )
    assert solver_text("The maximum number of function evaluations is exceeded.", False) == (
        "stopped at the function-evaluation limit"
    )
    assert solver_text("`gtol` termination condition is satisfied.", False) == (
        "stopped before convergence"
    )
    assert solver_text("some `new` wording", True) == "some new wording"


def test_outlier_poses_are_labelled_with_the_numbering_the_json_states():
    # calibrate writes file lines into outlier_poses (issue 13.7); the page said "1-based"
    data = make_result(seed=7)
    data["outlier_poses"] = [12, 40]
    data["outlier_numbering"] = "file line (1-based, comment and header lines counted)"
    html = render_report([data])
    assert "Outlier poses (file line (1-based, comment and header lines counted);" in html
    assert "12, 40</p>" in html
    del data["outlier_numbering"]  # an older result: pose numbers
    assert "Outlier poses (pose numbers, 1-based;" in render_report([data])
