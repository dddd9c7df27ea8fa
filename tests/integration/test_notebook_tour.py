"""Issue 11.2 (Must show): the example of docs/python-api.md runs and prints a before/after
table in which calibration lowers every error — run as a user would, in a fresh directory."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "notebook_tour.py"


def _table(stdout: str) -> dict[str, tuple[float, float]]:
    lines = stdout.splitlines()
    start = lines.index("before / after [mm]")
    assert lines[start + 1].split() == ["quantity", "before", "after"]
    rows = {}
    for line in lines[start + 2 :]:
        *label, before, after = line.split()
        rows[" ".join(label)] = (float(before), float(after))
    return rows


def test_the_notebook_tour_runs_and_calibration_lowers_every_error(tmp_path):
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), "out"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rows = _table(done.stdout)
    assert set(rows) == {
        "calibration wire reading RMS",
        "validation TCP position error RMS",
        "ISO 9283 TCP error RMS",
        "ISO 9283 AP_P max",
    }
    for label, (before, after) in rows.items():
        assert after < before, label
    # on poses the fit never saw the TCP error drops by more than 3× (σ 0.05 mm readings
    # against DH errors of σ 0.5 mm, 0.05°)
    before, after = rows["validation TCP position error RMS"]
    assert after < before / 3
    # every step left its file, each declaring its units
    out = tmp_path / "out"
    for name in ("poses.csv", "data.csv", "truth.yaml", "calibrated.yaml", "result.json"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "data.csv").read_text().startswith("# length_unit: mm")
    page = (out / "report.html").read_text()
    assert page.lstrip().lower().startswith("<!doctype html") and "notebook tour" in page
    # the printed summaries are the reprs, not dataclass dumps
    assert "Calibration of 'se4300': wire model, 30 poses" in done.stdout
    assert "RobotModel(" not in done.stdout and "array(" not in done.stdout
