"""``wirecal demo``: runs on a fresh install with no argument, prints the Table 1 analogue,
writes its folder with the report, and is reproducible byte for byte."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from wirecal.cli._app import main
from wirecal.io import load_result_json, load_robot, read_measurements


def _run_demo(*args: str) -> tuple[int, str]:
    """The demo's exit code and stdout, on an 80-column terminal (COLUMNS=80, piped)."""
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, redirect_stdout(buf):
        mp.setenv("COLUMNS", "80")
        code = main(["demo", *args])
    return code, buf.getvalue()


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("demo") / "wirecal-demo"
    code, text = _run_demo("-o", str(out))
    assert code == 0
    return out, text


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


def test_demo_output_is_readable_at_80_columns(demo_dir):
    out, text = demo_dir
    lines = text.splitlines()
    assert max(len(line.rstrip()) for line in lines) <= 80
    assert "…" not in text  # no cell cut short
    start = next(k for k, line in enumerate(lines) if line.startswith("Table 1 analogue"))
    end = next(k for k, line in enumerate(lines) if line.startswith("d = distance error"))
    table1 = lines[start:end]
    head = " ".join(next(line for line in table1 if "system / model" in line).split())
    assert head == "system / model d max d mean d std p max p mean p std frame"
    # each identifiability note once, for the systems it applies to (here: all six)
    assert text.count("j1.a + j4.a") == 1
    assert "Identifiability notes (every system):" in text
    # the frame column says what the footnote says: "fit" (best-fit transform) exactly for
    # the registered rows of table1.json, "base" for the rest, and p mean as in the JSON
    rows = json.loads((out / "table1.json").read_text())
    printed = [line.split() for line in table1 if line.rstrip().endswith((" base", " fit"))]
    assert len(printed) == len(rows) == 7
    for cells, row in zip(printed, rows, strict=True):
        assert cells[-1] == ("fit" if row["registered"] else "base")
        assert cells[-3] == f"{row['position_mean_mm']:.2f}"
        assert row["registered"] == (row["model"] in ("distance",))
    assert "in the frame of column 'frame': base = the robot's base frame, fit = after" in (
        " ".join(text.split())
    )


def test_demo_report_is_under_1_mb_and_shows_the_summary_footnote(demo_dir):
    out, _ = demo_dir
    html = (out / "report.html").read_text(encoding="utf-8")
    assert (out / "report.html").stat().st_size < 1_000_000
    assert "in the frame of column &#x27;frame&#x27;" in html
    assert "<th>frame</th>" in html and html.count('<section id="result-') == 6
    # the same set-up is drawn once per rig and linked from the other sections
    assert html.count("The same robot poses and instrument as in") == 3


def test_demo_data_files_read_back_as_measurements(demo_dir):
    out, _ = demo_dir
    from wirecal.io import load_rig

    rig = load_rig("paper-multiplexed")
    ds = read_measurements(out / "data-paper-multiplexed.csv", load_robot("se4300"), rig.wire_names)
    assert ds.n_rows == 100 * 5  # 50 + 50 poses, 5 readings each
    assert set(ds.split) == {"calibration", "validation"}


def test_same_seed_gives_the_same_bytes(demo_dir, tmp_path):
    out, text = demo_dir
    again = tmp_path / "again"
    code, text_again = _run_demo("-o", str(again), "--no-report")
    assert code == 0
    names = sorted(p.name for p in again.iterdir())
    assert names == sorted(p.name for p in out.iterdir() if p.name != "report.html")
    for name in names:
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    # and the same printed tables, notes and numbers (all but the closing "wrote …" lines)
    body = text[: text.index("wrote ")]
    assert body and text_again[: text_again.index("wrote ")] == body


def test_bad_demo_option_exits_2_with_one_line(capsys, tmp_path):
    assert main(["demo", "-o", str(tmp_path / "x"), "--repeats", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--repeats" in err
