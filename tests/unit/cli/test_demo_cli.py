"""``wirecal demo``: runs on a fresh install with no argument, prints the Table 1 analogue,
writes its folder with the report, and is reproducible byte for byte."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from wirecal.cli._app import main
from wirecal.io import load_result_json, load_robot, read_measurements


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("demo") / "wirecal-demo"
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main(["demo", "-o", str(out)])
    assert code == 0
    return out, buf.getvalue()


def test_demo_prints_the_table_1_analogue(demo_dir):
    _, text = demo_dir
    assert "Table 1 analogue" in text
    for system in ("S2 1D", "S3 multiplexed", "S1 3-wire", "before"):
        assert system in text
    assert "j1.a + j4.a" in text  # the paper's "multiple solutions", explained


def test_demo_writes_data_calibrated_robots_results_and_report(demo_dir):
    out, _ = demo_dir
    for rig in ("paper-1d", "paper-multiplexed", "paper-3wire"):
        assert (out / f"data-{rig}.csv").is_file()
    results = sorted(out.glob("result-*.json"))
    assert len(results) == 6  # five paper systems × models + the wrap-ignored 1D
    mean_after = {}
    for path in results:
        data = load_result_json(path)
        assert data["success"] is True
        stats = data["validation"]["stats"]
        mean_after[path.stem] = stats["position_after"]["mean_mm"]
        if not path.stem.endswith("-straight"):
            assert stats["position_after"]["mean_mm"] < stats["position_before"]["mean_mm"]
    # ignoring the pulley wrap (the paper's eq. (7)) costs accuracy on the same data
    assert (
        mean_after["result-paper-1d-point-distance-straight"]
        > 3 * (mean_after["result-paper-1d-point-distance"])
    )
    for path in out.glob("calibrated-*.yaml"):
        assert load_robot(path).n_axes == 4
    html = (out / "report.html").read_text(encoding="utf-8")
    assert html.startswith("<!DOCTYPE html>") and "<img" in html and "http://" not in html
    assert len(json.loads((out / "table1.json").read_text())) == 7


def test_demo_data_files_read_back_as_measurements(demo_dir):
    out, _ = demo_dir
    from wirecal.io import load_rig

    rig = load_rig("paper-multiplexed")
    ds = read_measurements(out / "data-paper-multiplexed.csv", load_robot("se4300"), rig.wire_names)
    assert ds.n_rows == 100 * 5  # 50 + 50 poses, 5 readings each
    assert set(ds.split) == {"calibration", "validation"}


def test_same_seed_gives_the_same_bytes(demo_dir, tmp_path):
    out, _ = demo_dir
    again = tmp_path / "again"
    assert main(["demo", "-o", str(again), "--no-report"]) == 0
    names = sorted(p.name for p in again.iterdir())
    assert names == sorted(p.name for p in out.iterdir() if p.name != "report.html")
    for name in names:
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_bad_demo_option_exits_2_with_one_line(capsys, tmp_path):
    assert main(["demo", "-o", str(tmp_path / "x"), "--repeats", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--repeats" in err
