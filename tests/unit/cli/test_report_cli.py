"""``wirecal report``: writes the HTML of result JSON files; bad input is exit code 2."""

from __future__ import annotations

import numpy as np

from wirecal.cli._app import main
from wirecal.identification import PositionModel, calibrate
from wirecal.io import load_robot, result_to_dict, save_result_json
from wirecal.kinematics import tcp_positions


def _result_json(path, seed: int) -> None:
    """A real SE4300 calibration: 20 poses, 0.3 mm on every link length, 20 µm noise."""
    rng = np.random.default_rng(seed)
    robot = load_robot("se4300")
    lo = np.array([a.limits[0] for a in robot.axes])
    hi = np.array([a.limits[1] for a in robot.axes])
    q = rng.uniform(0.6 * lo, 0.6 * hi, size=(20, robot.n_axes))
    x = robot.parameter_vector()
    x_true = x.copy()
    x_true[[0, 5, 10, 15]] += 0.3e-3  # j1.a … j4.a [m]
    points = tcp_positions(robot, q, x_true) + rng.normal(0.0, 20e-6, (20, 3))
    result = calibrate(PositionModel.build(robot, q, points, sigma=20e-6))
    save_result_json(path, result_to_dict(result, dataset_file=f"seed-{seed}.csv"))


def test_report_of_two_results_is_written_with_exit_code_0(tmp_path, capsys):
    a, b, out = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "report.html"
    _result_json(a, 1)
    _result_json(b, 2)
    code = main(["report", str(a), str(b), "-o", str(out), "--title", "Two <runs>"])
    assert code == 0
    html = out.read_text(encoding="utf-8")
    assert "<title>Two &lt;runs&gt;</title>" in html
    assert html.count('<section id="result-') == 2
    assert "seed-1.csv" in html and "seed-2.csv" in html
    assert "<img" in html and "https://" not in html
    assert capsys.readouterr().out.startswith(f"wrote {out} (2 results, ")


def test_report_of_invalid_json_is_a_one_line_error_with_exit_code_2(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "wirecal-result/1",', encoding="utf-8")
    out = tmp_path / "report.html"
    assert main(["report", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {bad}: line 1, column 31: invalid JSON") and err.count("\n") == 1
    assert not out.exists()


def test_report_of_a_missing_file_or_another_format_is_exit_code_2(tmp_path, capsys):
    out = tmp_path / "report.html"
    assert main(["report", str(tmp_path / "nope.json"), "-o", str(out)]) == 2
    assert "nope.json: file not found" in capsys.readouterr().err
    other = tmp_path / "other.json"
    other.write_text('{"format": "something/2"}', encoding="utf-8")
    assert main(["report", str(other), "-o", str(out)]) == 2
    assert "field 'format': expected 'wirecal-result/1'" in capsys.readouterr().err
    assert not out.exists()


def test_report_of_a_malformed_block_is_exit_code_2(tmp_path, capsys):
    import json

    path = tmp_path / "a.json"
    _result_json(path, 3)
    data = json.loads(path.read_text(encoding="utf-8"))
    data["parameters"] = "none"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert main(["report", str(path), "-o", str(tmp_path / "r.html")]) == 2
    assert "results[0]: field 'parameters': expected a list of mappings" in capsys.readouterr().err


def test_report_without_an_output_option_is_a_usage_error(tmp_path, capsys):
    path = tmp_path / "a.json"
    _result_json(path, 4)
    assert main(["report", str(path)]) == 2
    assert "--output" in capsys.readouterr().err
